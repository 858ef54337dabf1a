//! Certificates made at test time (`rcgen`): a CA, router and node certificates it signs,
//! and the rogue ones (another CA's, an expired one). Nothing here is committed; every
//! key is written 0600 into the test's scratch folder.

use rcgen::{
    date_time_ymd, BasicConstraints, CertificateParams, DnType, ExtendedKeyUsagePurpose, IsCa,
    Issuer, KeyPair, KeyUsagePurpose,
};
use std::os::unix::fs::OpenOptionsExt;
use std::path::Path;

/// A certificate authority: its certificate (PEM) and what it signs with.
pub struct Ca {
    /// Its self-signed certificate (PEM): what the hosts trust.
    pub pem: String,
    issuer: Issuer<'static, KeyPair>,
}

/// Validity of an issued certificate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Validity {
    /// Valid from 2020 to 2100.
    Current,
    /// Valid in 2020 only: expired now.
    Expired,
}

impl Ca {
    /// A new CA named `name`.
    pub fn new(name: &str) -> Ca {
        let mut p = CertificateParams::new(Vec::<String>::new()).expect("CA params");
        p.distinguished_name.push(DnType::CommonName, name);
        p.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
        p.key_usages = vec![KeyUsagePurpose::KeyCertSign, KeyUsagePurpose::CrlSign];
        let key = KeyPair::generate().expect("CA key");
        let pem = p.self_signed(&key).expect("CA certificate").pem();
        Ca {
            pem,
            issuer: Issuer::new(p, key),
        }
    }

    /// A certificate for `name` with subject alternative names `sans` (IP addresses or
    /// host names), usable on both sides of a link: `(certificate PEM, key PEM)`.
    pub fn issue(&self, name: &str, sans: &[&str], validity: Validity) -> (String, String) {
        let sans: Vec<String> = sans.iter().map(|s| (*s).to_owned()).collect();
        let mut p = CertificateParams::new(sans).expect("certificate params");
        p.distinguished_name.push(DnType::CommonName, name);
        p.extended_key_usages = vec![
            ExtendedKeyUsagePurpose::ServerAuth,
            ExtendedKeyUsagePurpose::ClientAuth,
        ];
        p.key_usages = vec![KeyUsagePurpose::DigitalSignature];
        (p.not_before, p.not_after) = match validity {
            Validity::Current => (date_time_ymd(2020, 1, 1), date_time_ymd(2100, 1, 1)),
            Validity::Expired => (date_time_ymd(2020, 1, 1), date_time_ymd(2021, 1, 1)),
        };
        let key = KeyPair::generate().expect("key");
        let cert = p.signed_by(&key, &self.issuer).expect("signing");
        (cert.pem(), key.serialize_pem())
    }

    /// Writes `<dir>/ca.pem` (this CA) and `<dir>/<stem>.pem`, `<dir>/<stem>-key.pem` (a
    /// certificate it issues, as [`Ca::issue`]).
    pub fn write_host(&self, dir: &Path, stem: &str, name: &str, sans: &[&str], v: Validity) {
        std::fs::create_dir_all(dir).expect("certs folder");
        std::fs::write(dir.join("ca.pem"), &self.pem).expect("ca.pem");
        let (cert, key) = self.issue(name, sans, v);
        std::fs::write(dir.join(format!("{stem}.pem")), cert).expect("certificate");
        write_secret(&dir.join(format!("{stem}-key.pem")), &key);
    }
}

/// Writes a private key, readable by its owner only.
pub fn write_secret(path: &Path, text: &str) {
    use std::io::Write;
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .mode(0o600)
        .open(path)
        .expect("key file");
    f.write_all(text.as_bytes()).expect("writing a key");
}
