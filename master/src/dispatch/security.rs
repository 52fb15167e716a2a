//! How the master talks to its workers: TLS verified against a given CA (optionally with a client
//! certificate), and the shared token on every call.

use crate::config::Dispatch;
use anyhow::{Context, bail};
use std::path::Path;
use tonic::metadata::{AsciiMetadataValue, MetadataValue};
use tonic::transport::{Certificate, ClientTlsConfig, Endpoint, Identity};

/// TLS and the token, read once from the files the dispatch settings name.
#[derive(Clone, Default)]
pub struct Security {
    tls: Option<ClientTls>,
    token: Option<AsciiMetadataValue>,
}

#[derive(Clone)]
struct ClientTls {
    ca: Certificate,
    identity: Option<Identity>,
    domain: Option<String>,
}

impl std::fmt::Debug for Security {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Security")
            .field("tls", &self.tls.is_some())
            .field("token", &self.token.is_some())
            .finish()
    }
}

fn read_pem(path: &Path, what: &str, label: &str) -> anyhow::Result<Vec<u8>> {
    let bytes = std::fs::read(path)
        .with_context(|| format!("{what} {}: cannot read it", path.display()))?;
    holds_pem(path, what, label, bytes)
}

/// [`read_pem`] for a private key: refused if users other than its owner may read it, as the worker
/// refuses its own key and both refuse a loose token file (`worker::secret`).
fn read_private_pem(path: &Path, what: &str, label: &str) -> anyhow::Result<Vec<u8>> {
    let bytes = worker::secret::read_secret(path, what)?;
    holds_pem(path, what, label, bytes)
}

/// `bytes` of the file `path` if they hold at least one PEM block whose label ends in `label`.
fn holds_pem(path: &Path, what: &str, label: &str, bytes: Vec<u8>) -> anyhow::Result<Vec<u8>> {
    let text = String::from_utf8_lossy(&bytes);
    let found = text
        .lines()
        .any(|l| l.starts_with("-----BEGIN ") && l.trim_end().ends_with(&format!("{label}-----")));
    if !found {
        bail!("{what} {}: holds no PEM {label}", path.display());
    }
    Ok(bytes)
}

impl Security {
    /// Plaintext, no token: what the master's own local workers get.
    pub fn none() -> Security {
        Security::default()
    }

    /// Reads the CA, the client certificate and key, and the token (`token_file`, else `HEREDITY_TOKEN`)
    /// that `dispatch` names, and checks them, naming the file at fault.
    pub fn from_dispatch(dispatch: &Dispatch) -> anyhow::Result<Security> {
        let token = worker::auth::load_token(dispatch.token_file.as_deref())?;
        let token = match token {
            Some(t) => {
                let mut v: AsciiMetadataValue = MetadataValue::try_from(t.header_value())
                    .context("the token does not fit in a header")?;
                // Kept out of debug output of the request.
                v.set_sensitive(true);
                Some(v)
            }
            None => None,
        };
        let tls = match &dispatch.ca {
            None => None,
            Some(ca) => {
                let ca = Certificate::from_pem(read_pem(ca, "dispatch.ca (--ca)", "CERTIFICATE")?);
                let identity = match (&dispatch.client_cert, &dispatch.client_key) {
                    (Some(c), Some(k)) => Some(Identity::from_pem(
                        read_pem(c, "dispatch.client_cert (--client-cert)", "CERTIFICATE")?,
                        read_private_pem(k, "dispatch.client_key (--client-key)", "PRIVATE KEY")?,
                    )),
                    _ => None,
                };
                let tls = ClientTls {
                    ca,
                    identity,
                    domain: dispatch.tls_domain.clone(),
                };
                // Parses the certificates and key now, so that a bad file stops the master at start-up.
                Endpoint::from_static("https://check.invalid")
                    .tls_config(tls.config(None))
                    .map_err(|e| anyhow::anyhow!("{}", chain(&e)))
                    .context("cannot use the CA, client certificate or client key")?;
                Some(tls)
            }
        };
        Ok(Security { tls, token })
    }

    /// Whether a CA is given (https:// workers, and dns:/// workers over TLS).
    pub fn tls(&self) -> bool {
        self.tls.is_some()
    }

    /// Whether the master shows a client certificate.
    pub fn has_client_cert(&self) -> bool {
        self.tls.as_ref().is_some_and(|t| t.identity.is_some())
    }

    /// Whether a token is sent.
    pub fn has_token(&self) -> bool {
        self.token.is_some()
    }

    /// An endpoint for `url` (http:// or https://). `server_name` is the name the worker's certificate
    /// must carry when it differs from the URL's host (a resolved address of a DNS name); the
    /// `tls_domain` setting overrides both.
    pub fn endpoint(&self, url: &str, server_name: Option<&str>) -> anyhow::Result<Endpoint> {
        let endpoint = Endpoint::from_shared(url.to_string())
            .map_err(|e| anyhow::anyhow!("worker address {url:?} is not a valid URL: {e}"))?;
        if !url.starts_with("https://") {
            return Ok(endpoint);
        }
        let Some(tls) = &self.tls else {
            bail!(
                "worker {url} uses TLS: give the CA that signed its certificate (--ca or dispatch.ca)"
            );
        };
        endpoint
            .tls_config(tls.config(server_name))
            .map_err(|e| anyhow::anyhow!("TLS settings for {url}: {}", chain(&e)))
    }

    /// Adds the token to a request.
    pub fn authorize<T>(&self, request: &mut tonic::Request<T>) {
        if let Some(t) = &self.token {
            request.metadata_mut().insert("authorization", t.clone());
        }
    }
}

impl ClientTls {
    fn config(&self, server_name: Option<&str>) -> ClientTlsConfig {
        let mut c = ClientTlsConfig::new().ca_certificate(self.ca.clone());
        if let Some(id) = &self.identity {
            c = c.identity(id.clone());
        }
        if let Some(d) = self.domain.as_deref().or(server_name) {
            c = c.domain_name(d);
        }
        c
    }
}

/// An error and its sources, outermost first.
fn chain(e: &(dyn std::error::Error + 'static)) -> String {
    let mut m = e.to_string();
    let mut src = e.source();
    while let Some(s) = src {
        let t = s.to_string();
        if !m.contains(&t) {
            m.push_str(": ");
            m.push_str(&t);
        }
        src = s.source();
    }
    m
}
