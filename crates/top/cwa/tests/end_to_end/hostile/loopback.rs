//! Nothing listens beyond loopback, and both loopbacks are held.

use super::{serve, temp_dir};
use crate::support;
use crate::support::{cwa, Run};
use support::authed;

#[test]
fn nothing_listens_beyond_loopback_without_remote() {
    let dir = temp_dir("bind");
    for flag in ["--http", "--link"] {
        let o = cwa()
            .args(["serve", "--duration-s", "1", flag, "0.0.0.0:0"])
            .current_dir(&dir)
            .outcome();
        let err = &o.stderr;
        assert!(!o.status.success(), "{flag}: {err}");
        assert!(
            err.contains(flag)
                && err.contains("not a loopback address")
                && err.contains("--remote"),
            "{err}"
        );
        assert!(o.stdout.is_empty(), "nothing was announced: {}", o.stdout);
    }
    // A token file others may read is refused, naming it.
    let dir = temp_dir("token-file");
    let f = dir.join("token");
    std::fs::write(&f, "a".repeat(40)).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o644)).unwrap();
    let err = cwa()
        .args(["serve", "--duration-s", "1", "--token-file"])
        .arg(&f)
        .fails();
    assert!(err.contains("0644") && err.contains("chmod 600"), "{err}");
}

#[test]
fn the_page_is_served_on_both_loopbacks_and_the_joystick_stays_home() {
    let (srv, _d) = serve("loopbacks", &[]);
    let port = srv.http.rsplit_once(':').unwrap().1.to_string();
    // [::1] is served too (where IPv6 loopback exists), so that no other
    // program can take `localhost`'s port there.
    let v6 = format!("[::1]:{port}");
    if std::net::TcpStream::connect(&v6).is_ok() {
        let r = authed(&v6, &srv.token, "GET", "/state", None);
        assert_eq!(r.status, 200, "{r:?}");
    } else {
        assert!(
            std::net::TcpListener::bind(&v6).is_err(),
            "[::1]:{port} is free: the server should hold it"
        );
    }
    // A plain joystick to another machine is refused before it connects.
    let err = cwa()
        .args([
            "joystick",
            "--connect",
            "192.0.2.1:7420",
            "--input",
            "keyboard",
        ])
        .env("CWA_TOKEN", &srv.token)
        .fails();
    assert!(err.contains("--tls --pin"), "{err}");
}
