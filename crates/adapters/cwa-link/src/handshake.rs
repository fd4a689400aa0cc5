//! The client's side of the handshake (`docs/PROTOCOL.md`): a `hello`
//! with a fresh nonce; the server's `challenge`, whose proof is checked
//! before anything else is sent (a program squatting the server's port
//! cannot make it, and learns nothing); the client's `auth`; then the
//! server's welcome, the first sealed frame, opened with the session's
//! key ([`crate::seal`]).

use crate::protocol::{decode_server, ClientMsg, Role, ServerMsg, PROTOCOL_VERSION};
use crate::seal::Channel;
use cwa_net::{Side, Token};

/// A handshake under way.
#[derive(Debug, Clone)]
pub struct ClientHandshake {
    nonce: String,
    role: Role,
}

/// How the server answered the `hello`.
#[derive(Debug, Clone)]
pub enum Answer {
    /// Send this `auth`, then read the welcome through this channel's
    /// opener ([`open_welcome`]); the channel seals every later frame.
    Auth(ClientMsg, Box<Channel>),
    /// The server refused, with its reason.
    Refused(String),
    /// The server reported an error, with its reason.
    Error(String),
}

/// The words for a server that does not prove the run's token.
pub const NOT_THE_SERVER: &str = "the server does not prove that it knows the run's token, so \
     nothing was sent to it: it is another program on that port (perhaps an older `cwa serve`, \
     or one of another run), or this joystick's token is not the run's (check --token-file or \
     CWA_TOKEN against the token `cwa serve` printed)";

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
        Ok((Self { nonce, role }, hello))
    }

    /// The answer to the server's reply to the `hello`: its challenge is
    /// checked against `token` (an error, and nothing sent, when the server
    /// does not prove it), and the `auth` and the session's channel made.
    pub fn answer(&self, token: &Token, reply: &ServerMsg) -> Result<Answer, String> {
        match reply {
            ServerMsg::Challenge { nonce, proof } => {
                if !token.check_proof(Side::Server, &self.nonce, nonce, proof) {
                    return Err(NOT_THE_SERVER.into());
                }
                let auth = ClientMsg::Auth {
                    proof: token.proof(Side::Client, nonce, &self.nonce),
                };
                let channel = Channel::client(token, &self.nonce, nonce);
                Ok(Answer::Auth(auth, Box::new(channel)))
            }
            ServerMsg::Refused { reason } => Ok(Answer::Refused(reason.clone())),
            ServerMsg::Error { reason } => Ok(Answer::Error(reason.clone())),
            other => Err(format!("unexpected reply to the hello: {other:?}")),
        }
    }

    /// The role asked for.
    pub fn role(&self) -> Role {
        self.role
    }
}

/// The server's reply to `auth`, `line` (without its newline): a sealed
/// welcome (opened through `channel`, and for the role asked), or a plain
/// `refused` or `error` (the proof was not accepted, or the seat is
/// taken). Anything else is an error: an unsealed welcome, or one whose
/// seal does not check out, did not come from the server that proved the
/// token.
pub fn open_welcome(line: &[u8], channel: &mut Channel, role: Role) -> Result<ServerMsg, String> {
    if line.first() == Some(&b'{') {
        return match decode_server(line).map_err(|e| e.to_string())? {
            m @ (ServerMsg::Refused { .. } | ServerMsg::Error { .. }) => Ok(m),
            other => Err(format!(
                "the server's reply to auth is not sealed (protocol version \
                 {PROTOCOL_VERSION} seals it): {other:?}"
            )),
        };
    }
    let json = channel.opener.open(line).map_err(|e| e.to_string())?;
    let msg = decode_server(json).map_err(|e| e.to_string())?;
    match &msg {
        ServerMsg::Welcome { role: r, .. } if *r != role => Err(format!(
            "the server welcomed this client as {r:?}, not as the {role:?} it asked to be"
        )),
        ServerMsg::Welcome { .. } | ServerMsg::Refused { .. } | ServerMsg::Error { .. } => Ok(msg),
        other => Err(format!("unexpected reply to auth: {other:?}")),
    }
}

/// A finished handshake: the server's last word, and, after a welcome,
/// the session's channel that seals and opens every later frame.
#[derive(Debug, Clone)]
pub struct Handshaken {
    /// `welcome`, `refused` or `error`.
    pub last: ServerMsg,
    /// The session's channel (`Some` after a welcome).
    pub channel: Option<Channel>,
}

/// The whole handshake over a blocking line transport (tests, benchmarks,
/// simple clients): `send` writes one line (the newline included),
/// `recv` reads one (its newline kept or not).
pub fn blocking_handshake(
    token: &Token,
    role: Role,
    client: Option<String>,
    mut send: impl FnMut(&str) -> std::io::Result<()>,
    mut recv: impl FnMut() -> std::io::Result<String>,
) -> Result<Handshaken, String> {
    let (hs, hello) = ClientHandshake::start(role, client)?;
    send(&crate::protocol::encode(&hello)).map_err(|e| e.to_string())?;
    let mut next = || -> Result<String, String> {
        let line = recv().map_err(|e| e.to_string())?;
        if line.is_empty() {
            return Err("the server closed the connection during the handshake".into());
        }
        Ok(line.trim_end().to_string())
    };
    let first = decode_server(next()?.as_bytes()).map_err(|e| e.to_string())?;
    match hs.answer(token, &first)? {
        Answer::Auth(a, mut channel) => {
            send(&crate::protocol::encode(&a)).map_err(|e| e.to_string())?;
            let last = open_welcome(next()?.as_bytes(), &mut channel, role)?;
            let welcomed = matches!(last, ServerMsg::Welcome { .. });
            Ok(Handshaken {
                last,
                channel: welcomed.then_some(*channel),
            })
        }
        Answer::Refused(_) | Answer::Error(_) => Ok(Handshaken {
            last: first,
            channel: None,
        }),
    }
}
