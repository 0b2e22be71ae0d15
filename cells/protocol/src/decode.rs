//! JSON in and out, with the version check every message gets before its fields are read.

use crate::VERSION;
use serde::Serialize;
use serde::de::DeserializeOwned;

#[derive(Debug, Clone, thiserror::Error)]
pub enum ProtocolError {
    #[error("not valid JSON: {0}")]
    Json(String),
    #[error("message has no `v` field (the protocol version, {VERSION})")]
    NoVersion,
    #[error("`v` is {0}; the protocol version is the number {VERSION}")]
    BadVersion(String),
    #[error("unknown protocol version {0}; this side speaks {VERSION}")]
    UnknownVersion(u64),
    #[error("bad message: {0}")]
    Fields(String),
}

/// Parses a message: JSON, then `v`, then the fields (unknown fields are errors).
pub fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, ProtocolError> {
    let value: serde_json::Value =
        serde_json::from_slice(bytes).map_err(|e| ProtocolError::Json(e.to_string()))?;
    match value.get("v").map(|v| (v, v.as_u64())) {
        None => return Err(ProtocolError::NoVersion),
        Some((v, None)) => return Err(ProtocolError::BadVersion(v.to_string())),
        Some((_, Some(v))) if v != VERSION as u64 => return Err(ProtocolError::UnknownVersion(v)),
        Some(_) => {}
    }
    serde_json::from_value(value).map_err(|e| ProtocolError::Fields(e.to_string()))
}

pub fn encode<T: Serialize>(message: &T) -> Vec<u8> {
    serde_json::to_vec(message).expect("protocol messages always serialise")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{MoveRequest, Twist};

    #[test]
    fn checks_the_version_before_the_fields() {
        assert!(matches!(
            decode::<Twist>(b"{\"vx\":1}"),
            Err(ProtocolError::NoVersion)
        ));
        assert!(matches!(
            decode::<Twist>(b"{\"v\":9,\"nonsense\":1}"),
            Err(ProtocolError::UnknownVersion(9))
        ));
        assert!(matches!(decode::<Twist>(b"[1,2"), Err(ProtocolError::Json(_))));
        // Present but not the number: said so, not "no `v` field".
        let e = decode::<Twist>(br#"{"v":"1"}"#).unwrap_err();
        assert!(matches!(e, ProtocolError::BadVersion(_)), "{e}");
        assert_eq!(
            e.to_string(),
            "`v` is \"1\"; the protocol version is the number 1"
        );
        // JSON has no NaN or infinity; a number past a double's range is not JSON either.
        let e = decode::<Twist>(br#"{"v":1,"vx":1e999,"vy":0,"vz":0,"wz":0}"#).unwrap_err();
        assert!(matches!(e, ProtocolError::Json(_)), "{e}");
        let e = decode::<MoveRequest>(br#"{"v":1,"pose":[0,0,0,1,0,0,0],"speeed":1}"#).unwrap_err();
        assert!(e.to_string().contains("speeed"), "{e}");
    }

    #[test]
    fn round_trips() {
        let t = Twist::new(0.1, -0.2, 0.0, 0.5);
        assert_eq!(decode::<Twist>(&encode(&t)).unwrap(), t);
    }
}
