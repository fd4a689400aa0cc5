//! `--remote`: TLS, and a joystick that pins the certificate.

use super::temp_dir;
use crate::support;
use crate::support::Run;
use support::{request, serve_with};

/// `GET path` over TLS trusting only `pin`, with the token: the reply.
fn https_get(addr: &str, pin: &str, path: &str, token: &str) -> Result<String, String> {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(async {
        let tls = cwa_net::ClientTls::pinned_for_addr(
            cwa_net::Fingerprint::parse(pin).map_err(|e| e.to_string())?,
            addr,
            &[b"http/1.1"],
        )
        .map_err(|e| e.to_string())?;
        let mut c = cwa_net::connect(addr, Some(&tls)).await.map_err(|e| e.to_string())?;
        let req = format!(
            "GET {path} HTTP/1.1\r\nHost: {addr}\r\nAuthorization: Bearer {token}\r\nConnection: close\r\n\r\n"
        );
        c.write_all(req.as_bytes()).await.map_err(|e| e.to_string())?;
        c.flush().await.map_err(|e| e.to_string())?;
        let mut out = Vec::new();
        let _ = c.read_to_end(&mut out).await;
        Ok(String::from_utf8_lossy(&out).into_owned())
    })
}

#[test]
fn remote_serving_speaks_tls_and_the_joystick_pins_its_certificate() {
    let dir = temp_dir("tls");
    let tls_dir = dir.join("tls");
    let args = ["--remote", "--tls-dir", tls_dir.to_str().unwrap()];
    let srv = serve_with(&dir, 60.0, &args);
    let fp = srv
        .said
        .iter()
        .find_map(|l| l.strip_prefix("tls fingerprint "))
        .expect("the fingerprint line")
        .to_string();
    assert!(fp.starts_with("sha256:") && fp.len() == 71, "{fp}");
    assert!(
        srv.said.iter().any(|l| l.starts_with("open https://")),
        "{:?}",
        srv.said
    );
    // The fingerprint is the certificate's, as openssl would print it.
    let pem = std::fs::read_to_string(tls_dir.join("cert.pem")).unwrap();
    let b64: String = pem.lines().filter(|l| !l.starts_with("-----")).collect();
    let der = base64_decode(&b64);
    assert_eq!(cwa_net::Fingerprint::of(&der).to_string(), fp);
    // The page and /state over https, with the pin.
    let r = https_get(&srv.http, &fp, "/state", &srv.token).unwrap();
    assert!(
        r.starts_with("HTTP/1.1 200") && r.contains("\"cycle\""),
        "{r}"
    );
    // Plain HTTP to the TLS port gets nothing.
    let plain = request(&srv.http, "GET", "/", &[], None);
    assert_eq!(plain.status, 0, "{plain:?}");
    // Another pin: refused.
    let wrong = format!("sha256:{}", "0".repeat(64));
    let e = https_get(&srv.http, &wrong, "/state", &srv.token).unwrap_err();
    assert!(e.contains("not the pinned"), "{e}");
    // The joystick: pinned, it drives; another pin or plain TCP, refused.
    let script = support::script(&dir, "s.toml", "rate_hz = 50\nduration_s = 2.5\nkeyframes = [{ t_s = 0, fx = 0, fy = 0 }, { t_s = 0.3, fx = 8, fy = 0 }]\nat_end = \"disconnect\"\n");
    let js = |extra: &[&str]| {
        let mut c = support::joystick(&srv.link, &srv.token, &script);
        c.args(extra);
        c
    };
    let err = js(&["--tls", "--pin", &wrong]).fails();
    assert!(err.contains("not the pinned"), "{err}");
    let tcp = js(&[]).outcome();
    assert!(!tcp.status.success(), "plain TCP to a TLS link");
    js(&["--tls", "--pin", &fp]).ok();
    let s = https_get(&srv.http, &fp, "/state", &srv.token).unwrap();
    let body = &s[s.find("\r\n\r\n").unwrap() + 4..];
    let body = body.trim_start_matches(|c: char| c.is_ascii_hexdigit() || c == '\r' || c == '\n');
    let x: f64 = body
        .split("\"x_m\":")
        .nth(1)
        .and_then(|t| t.split([',', '}']).next())
        .and_then(|t| t.parse().ok())
        .unwrap_or(0.0);
    assert!(x > 0.3, "the pinned joystick drove the chair: {s}");
    drop(srv);
    // Run again: the kept certificate, the same fingerprint.
    let again = serve_with(&dir, 5.0, &args);
    assert!(
        again
            .said
            .iter()
            .any(|l| l == &format!("tls fingerprint {fp}")),
        "{:?}",
        again.said
    );
}

/// Standard base64 (for the PEM's body).
fn base64_decode(s: &str) -> Vec<u8> {
    const A: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = Vec::new();
    let (mut acc, mut bits) = (0u32, 0);
    for c in s.bytes().filter(|c| *c != b'=') {
        let v = A.iter().position(|a| *a == c).unwrap() as u32;
        acc = (acc << 6) | v;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    out
}
