#!/usr/bin/env bash
# Makes (once) the Python environment the MuJoCo checks and the cross-engine bench run in, and prints its
# python. It lives in the user's cache, outside the clone (CI clones afresh), and is remade whenever the
# pinned versions change or an install was cut short; HEREDITY_MUJOCO_VENV puts it elsewhere.
set -euo pipefail
venv=${HEREDITY_MUJOCO_VENV:-${XDG_CACHE_HOME:-${HOME:-/tmp}/.cache}/heredity/mujoco-venv}
pins="mujoco==4.2.0 yourdfpy==0.0.60 numpy==2.4.6"
if [[ ! -f "$venv/.pins" || "$(cat "$venv/.pins")" != "$pins" ]]; then
    rm -rf "$venv"
    mkdir -p "$(dirname "$venv")"
    # A Debian system Python needs python3-venv for this; install it if it is missing.
    if ! python3 -m venv "$venv" >/dev/null 2>&1; then
        rm -rf "$venv"
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-venv >/dev/null
        python3 -m venv "$venv" >/dev/null
    fi
    # Three tries: a network hiccup should not fail a test run.
    for try in 1 2 3; do
        # shellcheck disable=SC2086  # word splitting of the pinned list is meant
        if "$venv/bin/pip" install --quiet --disable-pip-version-check $pins >&2; then
            break
        fi
        (( try < 3 )) || { echo "mujoco venv: cannot install $pins from PyPI" >&2; exit 1; }
        sleep 10
    done
    echo "$pins" > "$venv/.pins"
fi
echo "$venv/bin/python"
