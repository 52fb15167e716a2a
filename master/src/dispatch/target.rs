//! What a `--worker` (or `[dispatch] workers` entry) names: one worker at a URL, or every address behind a
//! DNS name.

use std::fmt;

/// One entry of the worker list.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Target {
    /// One worker: `http://host:port` (plaintext) or `https://host:port` (TLS).
    Url(String),
    /// Every address a DNS name resolves to, re-resolved while the master runs: `dns:///host:port`.
    Dns {
        /// The name to resolve (also the TLS server name unless `tls_domain` says otherwise).
        host: String,
        /// The port every address serves on.
        port: u16,
    },
}

/// A worker list entry that is not one of the accepted forms.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "{entry:?} is not a worker address like http://host:50051, https://host:50051 or dns:///host:50051: {why}"
)]
pub struct BadTarget {
    /// The entry as given.
    pub entry: String,
    /// What is wrong with it.
    pub why: String,
}

impl Target {
    /// Parses one entry of the worker list.
    pub fn parse(entry: &str) -> Result<Target, BadTarget> {
        let bad = |why: &str| BadTarget {
            entry: entry.to_string(),
            why: why.to_string(),
        };
        if let Some(rest) = entry.strip_prefix("dns:") {
            // gRPC's naming: dns:[//authority/]host:port; an authority (a particular DNS server) is not
            // supported, the system resolver is used.
            let name = rest.strip_prefix("///").ok_or_else(|| {
                bad("write dns:///host:port (three slashes; no DNS server authority)")
            })?;
            let (host, port) = name
                .rsplit_once(':')
                .ok_or_else(|| bad("the port is missing (dns:///host:port)"))?;
            let port: u16 = port
                .parse()
                .map_err(|_| bad("the port is not a number in 1..=65535"))?;
            if port == 0 {
                return Err(bad("port 0 is not a port a worker listens on"));
            }
            let host_ok = !host.is_empty()
                && host.len() <= 253
                && host
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '.' || c == '_');
            if !host_ok {
                return Err(bad(
                    "the host must be a DNS name (letters, digits, '-', '.', '_')",
                ));
            }
            return Ok(Target::Dns {
                host: host.to_string(),
                port,
            });
        }
        if entry.starts_with("http://") || entry.starts_with("https://") {
            let uri: tonic::codegen::http::Uri = entry.parse().map_err(|e| bad(&format!("{e}")))?;
            if uri.host().is_none_or(str::is_empty) {
                return Err(bad("the host is missing"));
            }
            return Ok(Target::Url(entry.to_string()));
        }
        Err(bad("unknown scheme"))
    }

    /// Whether calls to this target use TLS: https:// URLs always, DNS names when `tls` is set (a CA is
    /// given).
    pub fn uses_tls(&self, tls: bool) -> bool {
        match self {
            Target::Url(u) => u.starts_with("https://"),
            Target::Dns { .. } => tls,
        }
    }
}

impl fmt::Display for Target {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Target::Url(u) => f.write_str(u),
            Target::Dns { host, port } => write!(f, "dns:///{host}:{port}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_three_forms_parse_and_print_back() {
        for s in [
            "http://10.0.0.5:50051",
            "https://host-a:50051",
            "dns:///workers.example:50051",
        ] {
            assert_eq!(Target::parse(s).unwrap().to_string(), s);
        }
        assert_eq!(
            Target::parse("dns:///workers.lab_1:7").unwrap(),
            Target::Dns {
                host: "workers.lab_1".into(),
                port: 7
            }
        );
    }

    #[test]
    fn bad_entries_say_what_is_wrong() {
        for (s, why) in [
            ("localhost:1", "unknown scheme"),
            ("dns://8.8.8.8/w:1", "three slashes"),
            ("dns:///w", "port is missing"),
            ("dns:///w:http", "not a number"),
            ("dns:///w:0", "port 0"),
            ("dns:///:50051", "DNS name"),
            ("dns:///a b:1", "DNS name"),
            ("http://", "http://"),
        ] {
            let e = Target::parse(s).unwrap_err().to_string();
            assert!(e.contains(why) && e.contains(s), "{s}: {e}");
        }
    }

    #[test]
    fn tls_follows_the_scheme_or_the_ca() {
        assert!(!Target::parse("http://a:1").unwrap().uses_tls(true));
        assert!(Target::parse("https://a:1").unwrap().uses_tls(false));
        assert!(Target::parse("dns:///a:1").unwrap().uses_tls(true));
        assert!(!Target::parse("dns:///a:1").unwrap().uses_tls(false));
    }
}
