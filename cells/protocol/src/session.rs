//! zenoh session configuration from cell.yaml's `zenoh` section, with command-line overrides.

use cell_config::{ZenohConfig, ZenohMode};

/// Where one side of the protocol listens and connects. Starts from cell.yaml; a test or a
/// second machine overrides pieces of it.
#[derive(Debug, Clone)]
pub struct Endpoints {
    pub mode: ZenohMode,
    pub listen: Vec<String>,
    pub connect: Vec<String>,
    pub multicast_scouting: bool,
}

impl From<&ZenohConfig> for Endpoints {
    fn from(z: &ZenohConfig) -> Self {
        Self {
            mode: z.mode,
            listen: z.listen.clone(),
            connect: z.connect.clone(),
            multicast_scouting: z.multicast_scouting,
        }
    }
}

/// The zenoh configuration for these endpoints.
pub fn zenoh_config(e: &Endpoints) -> zenoh::Result<zenoh::Config> {
    let mode = match e.mode {
        ZenohMode::Peer => "peer",
        ZenohMode::Client => "client",
        ZenohMode::Router => "router",
    };
    let mut c = zenoh::Config::default();
    c.insert_json5("mode", &format!("{mode:?}"))?;
    c.insert_json5("listen/endpoints", &serde_json::to_string(&e.listen)?)?;
    c.insert_json5("connect/endpoints", &serde_json::to_string(&e.connect)?)?;
    c.insert_json5("scouting/multicast/enabled", &e.multicast_scouting.to_string())?;
    Ok(c)
}
