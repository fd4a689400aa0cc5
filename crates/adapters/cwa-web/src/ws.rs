//! What the two WebSockets (`/ws`, `/link`) share: sends bounded in time
//! (a client that does not read is dropped), and the ping that finds a
//! client gone without a word.

use crate::WebLimits;
use axum::extract::ws::{Message, WebSocket};
use futures_util::stream::SplitSink;
use futures_util::SinkExt;
use std::time::Duration;

/// The sending half of a WebSocket.
pub type Tx = SplitSink<WebSocket, Message>;

/// Sends `msg` within `within`; false if it could not (the client does not
/// read, or has gone).
pub async fn send_within(tx: &mut Tx, msg: Message, within: Duration) -> bool {
    matches!(tokio::time::timeout(within, tx.send(msg)).await, Ok(Ok(())))
}

/// Sends `text` as a text message within the limits' send deadline.
pub async fn send_text(tx: &mut Tx, text: String, limits: &WebLimits) -> bool {
    send_within(tx, Message::Text(text.into()), limits.send_within).await
}

/// Pings: counts the pings not answered; a pong resets it.
#[derive(Debug, Default)]
pub struct Pinger {
    unanswered: u32,
}

impl Pinger {
    /// A pong came.
    pub fn pong(&mut self) {
        self.unanswered = 0;
    }

    /// The ping timer fired: sends a ping, or returns false when
    /// `limits.missed_pongs` pings have gone unanswered (drop the client).
    pub async fn ping(&mut self, tx: &mut Tx, limits: &WebLimits) -> bool {
        if self.unanswered >= limits.missed_pongs {
            return false;
        }
        self.unanswered += 1;
        send_within(tx, Message::Ping(Vec::new().into()), limits.send_within).await
    }
}
