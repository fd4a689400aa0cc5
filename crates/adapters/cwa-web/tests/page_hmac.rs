//! The page seals its link frames with its own HMAC-SHA256
//! (`assets/js/hmac.js`, synchronous so that frames never wait for the
//! event loop): run under Node, it must give, bit for bit, the proofs, the
//! session key and the frames' tags that the server computes with ring
//! (`cwa_net`). Skipped, and said so, where Node is not installed (the
//! browser tests check the same end to end: the server refuses a frame
//! whose tag is wrong, so a wrong HMAC cannot drive).

use cwa_net::{Direction, Side, Token};
use std::process::Command;

/// The page's HMAC of each `(key as hex, message)`, as Node runs
/// `hmac.js`, in hex.
fn page_hmacs(pairs: &[(String, String)]) -> Option<Vec<String>> {
    let node = ["node", "nodejs"]
        .into_iter()
        .find(|n| Command::new(n).arg("--version").output().is_ok())?;
    let module = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/js/hmac.js");
    let script = format!(
        "import {{ hmacSha256, hex }} from {:?};\n\
         const enc = new TextEncoder();\n\
         const bytes = (h) => Uint8Array.from(h.match(/../g) || [], (b) => parseInt(b, 16));\n\
         const pairs = JSON.parse(process.argv[1]);\n\
         console.log(JSON.stringify(pairs.map(([k, m]) => hex(hmacSha256(bytes(k), enc.encode(m))))));",
        module.display().to_string()
    );
    let out = Command::new(node)
        .args(["--input-type=module", "-e", &script])
        .arg(serde_json::to_string(pairs).unwrap())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    Some(serde_json::from_slice(&out.stdout).unwrap())
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

#[test]
fn the_pages_hmac_is_the_servers() {
    let (cn, sn) = ("8c1f".repeat(8), "52d0".repeat(8));
    // Tokens across the block size (a key over 64 bytes is hashed first),
    // messages across it (the padding's edge at 55 and 56 bytes).
    let tokens = [
        "0123456789abcdef".repeat(4),
        "k".repeat(65),
        "k".repeat(200),
    ];
    let firsts = [cn.clone(), "m".repeat(30), "m".repeat(1000)];
    let mut pairs = vec![(hex(b"Jefe"), "what do ya want for nothing?".to_string())];
    let mut want =
        vec!["5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843".to_string()];
    for t in &tokens {
        let token = Token::parse(t, "test").unwrap();
        for f in &firsts {
            pairs.push((hex(t.as_bytes()), format!("cwa link v3 server\n{f}\n{sn}")));
            want.push(token.proof(Side::Server, f, &sn));
            pairs.push((hex(t.as_bytes()), format!("cwa link v3 client\n{sn}\n{f}")));
            want.push(token.proof(Side::Client, &sn, f));
        }
    }
    // The session key's raw bytes, as the page makes them.
    let t = &tokens[0];
    pairs.push((
        hex(t.as_bytes()),
        format!("cwa link v3 session\n{cn}\n{sn}"),
    ));
    let Some(got) = page_hmacs(&pairs) else {
        eprintln!(
            "skipped: Node is not installed (the browser tests check the page's tags end to end)"
        );
        return;
    };
    assert_eq!(&got[..want.len()], &want[..]);
    // A frame's tag under that key, as the page makes it, against the
    // server's.
    let raw = got.last().unwrap().clone();
    let json = r#"{"type":"stick","seq":6,"fx":2.5,"fy":-1.0}"#;
    let tag = page_hmacs(&[(raw, format!("cwa link v3 to-server\n7\n{json}"))]).unwrap();
    let token = Token::parse(t, "test").unwrap();
    assert_eq!(
        tag[0],
        token
            .session_key(&cn, &sn)
            .tag(Direction::ToServer, 7, json.as_bytes())
    );
}
