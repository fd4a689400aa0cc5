//! The client's side of the handshake over TCP (`docs/PROTOCOL.md`): a
//! `hello` with a fresh nonce; the server's `challenge`, whose proof is
//! checked before anything else is sent (a program squatting the server's
//! port cannot make it, and learns nothing); the client's `auth`.

use crate::protocol::{ClientMsg, Role, ServerMsg, PROTOCOL_VERSION};
use cwa_net::{Side, Token};

/// A handshake under way.
#[derive(Debug, Clone)]
pub struct ClientHandshake {
    nonce: String,
}

/// How the server answered the `hello`.
#[derive(Debug, Clone, PartialEq)]
pub enum Answer {
    /// Send this `auth`, then read the welcome.
    Auth(ClientMsg),
    /// The server refused, with its reason.
    Refused(String),
    /// The server reported an error, with its reason.
    Error(String),
}

impl ClientHandshake {
    /// Starts a handshake as `role`, named `client` in the server's logs:
    /// the state and the `hello` to send.
    pub fn start(role: Role, client: Option<String>) -> Result<(Self, ClientMsg), String> {
        let nonce = cwa_net::nonce().map_err(|e| e.to_string())?;
        let hello = ClientMsg::Hello {
            version: PROTOCOL_VERSION,
            role,
            nonce: Some(nonce.clone()),
            client,
        };
        Ok((Self { nonce }, hello))
    }

    /// The answer to the server's reply to the `hello`: its challenge is
    /// checked against `token` (an error, and nothing sent, when the server
    /// does not know the token), and the `auth` made.
    pub fn answer(&self, token: &Token, reply: &ServerMsg) -> Result<Answer, String> {
        match reply {
            ServerMsg::Challenge { nonce, proof } => {
                if !token.check_proof(Side::Server, &self.nonce, nonce, proof) {
                    return Err(
                        "the server does not know the run's token: it is not the `cwa \
                                serve` meant (a program squatting its port?), and nothing was \
                                sent to it"
                            .into(),
                    );
                }
                Ok(Answer::Auth(ClientMsg::Auth {
                    proof: token.proof(Side::Client, nonce, &self.nonce),
                }))
            }
            ServerMsg::Refused { reason } => Ok(Answer::Refused(reason.clone())),
            ServerMsg::Error { reason } => Ok(Answer::Error(reason.clone())),
            other => Err(format!("unexpected reply to the hello: {other:?}")),
        }
    }
}

/// The whole handshake over a blocking line transport (tests, benchmarks,
/// simple clients): `send` writes one line (the newline included),
/// `recv` reads one (its newline kept or not). Returns the server's last
/// word: `welcome`, `refused` or `error`.
pub fn blocking_handshake(
    token: &Token,
    role: Role,
    client: Option<String>,
    mut send: impl FnMut(&str) -> std::io::Result<()>,
    mut recv: impl FnMut() -> std::io::Result<String>,
) -> Result<ServerMsg, String> {
    let (hs, hello) = ClientHandshake::start(role, client)?;
    send(&crate::protocol::encode(&hello)).map_err(|e| e.to_string())?;
    let mut next = || -> Result<ServerMsg, String> {
        let line = recv().map_err(|e| e.to_string())?;
        if line.is_empty() {
            return Err("the server closed the connection during the handshake".into());
        }
        crate::protocol::decode_server(line.trim_end().as_bytes()).map_err(|e| e.to_string())
    };
    let first = next()?;
    match hs.answer(token, &first)? {
        Answer::Auth(a) => {
            send(&crate::protocol::encode(&a)).map_err(|e| e.to_string())?;
            next()
        }
        Answer::Refused(_) | Answer::Error(_) => Ok(first),
    }
}
