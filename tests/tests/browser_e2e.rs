//! The report and a replay page opened in a real headless Chromium at 1400 x 900, as a reader opens them:
//! the summary comparing the two encodings is on the first screen, every image loads and says what it shows,
//! the page has one title and an anchor on every section, and the replay advances when played, stops when
//! paused and follows its scrub bar.
//!
//! Skipped (with a message) when no Chromium is installed, unless `HEREDITY_REQUIRE_BROWSER` is set, as
//! `.ci/run` does after installing it.

mod support;

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;
use support::browser::{self, Browser};
use support::{binary, run_two_workers};

/// Short real runs (two local workers) of this build, one per encoding, and their report with gallery and
/// replays.
fn run_and_report(dir: &Path) -> PathBuf {
    let dbs: Vec<PathBuf> = ["tree", "lsystem"]
        .iter()
        .map(|encoding| {
            run_two_workers(
                dir,
                encoding,
                &format!(
                    "encoding = \"{encoding}\"\nseed = 11\npopulation_size = 6\ngenerations = 2\n\
                     [sim]\nduration = 3.0\n"
                ),
            )
        })
        .collect();
    let report = dir.join("report");
    let mut args = vec!["report".to_string()];
    for db in &dbs {
        args.extend(["--db".to_string(), db.display().to_string()]);
    }
    args.extend(["--bootstrap", "50", "--out"].map(String::from));
    let out = Command::new(binary("analysis"))
        .args(&args)
        .arg(&report)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    report
}

/// Where the screenshots go, to be looked at after a run: target/browser-e2e/.
fn screenshot_dir() -> PathBuf {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/browser-e2e");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Decodes a PNG screenshot and checks it shows something: its size, and more than a handful of colours.
fn check_screenshot(png_bytes: &[u8], name: &str) {
    std::fs::write(screenshot_dir().join(name), png_bytes).unwrap();
    let decoder = png::Decoder::new(std::io::Cursor::new(png_bytes));
    let mut reader = decoder.read_info().expect("the screenshot is a PNG");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert!(
        info.width >= 800 && info.height >= 600,
        "{name}: {}x{}",
        info.width,
        info.height
    );
    let channels = info.color_type.samples();
    let colours: std::collections::HashSet<&[u8]> =
        buf[..info.buffer_size()].chunks(channels).collect();
    assert!(
        colours.len() > 50,
        "{name} is nearly blank: {} colours",
        colours.len()
    );
}

/// Opens every folded part of the page and scrolls to every image in turn, as a reader would (the report's
/// images load lazily, and not at all inside a closed `<details>`), waiting at each for it to load, and
/// returns the images that did not load, by source. One call per image, so that a slow machine's browser
/// reaches every image within each call's time.
fn images_that_failed(b: &mut Browser) -> Vec<String> {
    b.eval("document.querySelectorAll('details').forEach(d => { d.open = true; })");
    let images = b.eval("document.images.length").as_u64().unwrap();
    for k in 0..images {
        b.eval(&format!(
            "(async () => {{ const img = document.images[{k}]; if (img.complete) return; \
               img.scrollIntoView(); const end = performance.now() + 20000; \
               while (!img.complete && performance.now() < end) await new Promise(r => setTimeout(r, 20)); \
             }})()"
        ));
    }
    let settled = b.wait_for(
        Duration::from_secs(60),
        "Array.from(document.images).every(i => i.complete)",
    );
    assert!(
        settled,
        "the report's images did not finish loading: {}",
        b.eval("Array.from(document.images).filter(i => !i.complete).map(i => i.getAttribute('src')).join(', ')")
    );
    let failed = b.eval(
        "Array.from(document.images).filter(i => i.naturalWidth === 0).map(i => i.getAttribute('src'))",
    );
    failed
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap_or("?").to_string())
        .collect()
}

/// The summary table is the page's first table, wholly inside the first 1400 x 900 screen, with both
/// encodings as columns and their difference beside them.
fn the_answer_is_on_the_first_screen(b: &mut Browser) {
    b.eval("scrollTo(0, 0)");
    let summary = b.eval(
        "(() => { const t = document.querySelector('table'); const r = t.getBoundingClientRect(); \
           return { section: t.closest('section')?.id ?? null, top: r.top, bottom: r.bottom, \
                    right: r.right, width: innerWidth, height: innerHeight, \
                    headers: Array.from(t.querySelectorAll('th')).map(th => th.textContent) }; })()",
    );
    assert_eq!(summary["section"], "summary", "{summary}");
    assert_eq!(
        (summary["width"].as_u64(), summary["height"].as_u64()),
        (Some(1400), Some(900)),
        "{summary}"
    );
    let headers: Vec<&str> = summary["headers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|h| h.as_str().unwrap())
        .collect();
    for column in [
        "trait",
        "lsystem",
        "tree",
        "lsystem − tree",
        "p",
        "higher h²",
    ] {
        assert!(
            headers.contains(&column),
            "no {column:?} column: {headers:?}"
        );
    }
    let (bottom, right) = (
        summary["bottom"].as_f64().unwrap(),
        summary["right"].as_f64().unwrap(),
    );
    assert!(
        summary["top"].as_f64().unwrap() >= 0.0 && bottom <= 900.0 && right <= 1400.0,
        "the summary is not inside the first screen: {summary}"
    );
}

#[test]
fn the_report_and_a_replay_show_in_a_real_browser() {
    let Some(mut b) = browser::launch_or_skip() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let report = run_and_report(dir.path());
    let index = report.join("index.html");

    b.set_viewport(1400, 900);
    b.open(&index);
    the_answer_is_on_the_first_screen(&mut b);
    assert_eq!(
        b.eval("document.querySelectorAll('h1').length"),
        1,
        "the page has one title"
    );
    let sections = b.eval("Array.from(document.querySelectorAll('section')).map(s => s.id)");
    let ids: Vec<&str> = sections
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert!(ids.len() >= 8, "sections: {ids:?}");
    assert!(
        ids.iter().all(|id| !id.is_empty()),
        "a section without an id: {ids:?}"
    );
    assert_eq!(
        b.eval(
            "Array.from(document.querySelectorAll('nav a')).filter(a => \
             !document.getElementById(a.getAttribute('href').slice(1))).length"
        ),
        0,
        "every entry of the contents leads to a section"
    );
    assert_eq!(
        b.eval(
            "Array.from(document.images).filter(i => !i.alt.trim()).map(i => i.getAttribute('src'))"
        ),
        serde_json::json!([]),
        "images without alt text"
    );
    let html = std::fs::read_to_string(&index).unwrap();
    let in_source = html.matches("<img ").count();
    let in_page = b.eval("document.images.length").as_u64().unwrap() as usize;
    assert_eq!(
        in_page, in_source,
        "the browser sees every <img> of index.html"
    );
    let gallery = b.eval("document.querySelectorAll('img[src^=\"gallery/\"]').length");
    assert!(
        gallery.as_u64().unwrap() >= 2,
        "the gallery's pictures are in the page: {gallery}"
    );
    assert_eq!(
        images_that_failed(&mut b),
        Vec::<String>::new(),
        "images that did not load"
    );
    b.eval("scrollTo(0, 0)");
    check_screenshot(&b.screenshot(), "report.png");

    // The first replay link of the gallery, as a reader would follow it.
    let link =
        b.eval("document.querySelector('a[href^=\"replays/\"]')?.getAttribute('href') ?? null");
    let Value::String(link) = link else {
        panic!("the gallery links no replay page");
    };
    b.open(&report.join(&link));
    assert!(
        b.wait_for(
            Duration::from_secs(20),
            "document.body.dataset.ready === '1'"
        ),
        "the replay page {link} never said it was drawn"
    );
    let frames = b
        .eval("Number(document.body.dataset.frames)")
        .as_u64()
        .unwrap();
    assert!(frames > 10, "{link} holds {frames} frames");
    let frame = |b: &mut Browser| {
        b.eval("Number(document.body.dataset.frame)")
            .as_u64()
            .unwrap()
    };
    assert_eq!(frame(&mut b), 0, "a replay opens at its first frame");
    check_screenshot(&b.screenshot(), "replay-start.png");

    b.eval("document.getElementById('play').click()");
    assert!(
        b.wait_for(
            Duration::from_secs(10),
            "Number(document.body.dataset.frame) >= 5"
        ),
        "the replay did not advance when played (frame {})",
        frame(&mut b)
    );
    b.eval("document.getElementById('pause').click(); window.pausedAt = performance.now()");
    let paused = frame(&mut b);
    assert_eq!(
        b.eval("document.body.dataset.playing"),
        "0",
        "the page does not say it paused"
    );
    // Asked of the page's own clock: several of its frame timers' periods later, still on the same frame.
    assert!(b.wait_for(
        Duration::from_secs(10),
        "performance.now() - window.pausedAt > 500"
    ));
    assert_eq!(frame(&mut b), paused, "the replay kept moving after pause");

    let last = frames - 1;
    b.eval(&format!(
        "(() => {{ const s = document.getElementById('scrub'); s.value = {last}; \
           s.dispatchEvent(new Event('input', {{bubbles: true}})); }})()"
    ));
    assert_eq!(
        frame(&mut b),
        last,
        "scrubbing to the end shows the last frame"
    );
    check_screenshot(&b.screenshot(), "replay-end.png");
}
