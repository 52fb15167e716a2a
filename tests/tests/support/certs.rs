//! Certificates made at test time with rcgen: a CA, worker (server) and master (client) certificates signed
//! by it, written as PEM files.

use rcgen::{
    BasicConstraints, CertificateParams, DnType, ExtendedKeyUsagePurpose, IsCa, Issuer, KeyPair,
    KeyUsagePurpose, date_time_ymd,
};
use std::path::{Path, PathBuf};

/// A certificate authority that signs the certificates of one test.
pub struct Ca {
    issuer: Issuer<'static, KeyPair>,
    /// Its certificate (PEM file).
    pub cert: PathBuf,
    dir: PathBuf,
}

/// A certificate and its private key, as PEM files.
pub struct Pair {
    /// The certificate chain.
    pub cert: PathBuf,
    /// The private key.
    pub key: PathBuf,
}

/// Whether a leaf certificate is valid now or expired.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Validity {
    /// rcgen's default, 1975 to 4096.
    Now,
    /// From 2020 to 2021.
    Expired,
}

impl Ca {
    /// A new CA named `name`, its certificate written to `dir/NAME-ca.pem`.
    pub fn new(dir: &Path, name: &str) -> Ca {
        let mut params = CertificateParams::new(Vec::<String>::new()).unwrap();
        params.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
        params
            .distinguished_name
            .push(DnType::CommonName, format!("{name} test CA"));
        params.key_usages = vec![
            KeyUsagePurpose::DigitalSignature,
            KeyUsagePurpose::KeyCertSign,
            KeyUsagePurpose::CrlSign,
        ];
        // rcgen's default validity, 1975 to 4096, holds now.
        let key = KeyPair::generate().unwrap();
        let cert = params.self_signed(&key).unwrap();
        let path = dir.join(format!("{name}-ca.pem"));
        std::fs::write(&path, cert.pem()).unwrap();
        Ca {
            issuer: Issuer::new(params, key),
            cert: path,
            dir: dir.to_path_buf(),
        }
    }

    /// A worker (server) certificate for `names` (DNS names or IP addresses), written as `FILE.pem` and
    /// `FILE.key`.
    pub fn server(&self, file: &str, names: &[&str], validity: Validity) -> Pair {
        self.leaf(file, names, validity, ExtendedKeyUsagePurpose::ServerAuth)
    }

    /// A client certificate for the master (mutual TLS).
    pub fn client(&self, file: &str) -> Pair {
        self.leaf(
            file,
            &["master.heredity.test"],
            Validity::Now,
            ExtendedKeyUsagePurpose::ClientAuth,
        )
    }

    fn leaf(
        &self,
        file: &str,
        names: &[&str],
        validity: Validity,
        usage: ExtendedKeyUsagePurpose,
    ) -> Pair {
        let mut params =
            CertificateParams::new(names.iter().map(|n| n.to_string()).collect::<Vec<_>>())
                .unwrap();
        params.distinguished_name.push(DnType::CommonName, names[0]);
        params.use_authority_key_identifier_extension = true;
        params.key_usages = vec![KeyUsagePurpose::DigitalSignature];
        params.extended_key_usages = vec![usage];
        if validity == Validity::Expired {
            params.not_before = date_time_ymd(2020, 1, 1);
            params.not_after = date_time_ymd(2021, 1, 1);
        }
        let key = KeyPair::generate().unwrap();
        let cert = params.signed_by(&key, &self.issuer).unwrap();
        let pair = Pair {
            cert: self.dir.join(format!("{file}.pem")),
            key: self.dir.join(format!("{file}.key")),
        };
        std::fs::write(&pair.cert, cert.pem()).unwrap();
        // Readable by its owner only, as worker and master require of a private key.
        heredity_tests::write_secret(&pair.key, key.serialize_pem());
        pair
    }
}
