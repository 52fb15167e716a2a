//! CPPN genomes as JSON: `{"nodes": [{"id": 10, "activation": "sine"}], "links": [{"innovation": 0,
//! "from": 0, "to": 9, "weight": 0.5}]}`. Floats round-trip bit for bit (serde_json `float_roundtrip`).

use super::CppnGenome;
use super::error::CppnError;
use super::genes::{Activation, HiddenNode, Link};
use serde::{Deserialize, Serialize};
use serde_json::Value;

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawNode {
    id: u64,
    activation: String,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGenome {
    nodes: Vec<RawNode>,
    links: Vec<Link>,
}

/// The genome as a JSON value.
pub fn to_value(g: &CppnGenome) -> Value {
    let raw = RawGenome {
        nodes: g
            .hidden()
            .iter()
            .map(|n| RawNode {
                id: n.id,
                activation: n.activation.name().to_string(),
            })
            .collect(),
        links: g.links().to_vec(),
    };
    // Integers, strings and finite floats always serialise.
    serde_json::to_value(raw).unwrap_or(Value::Null)
}

/// A genome from a JSON value, checked.
pub fn from_value(value: &Value) -> Result<CppnGenome, CppnError> {
    let raw = RawGenome::deserialize(value).map_err(|e| CppnError::Json(e.to_string()))?;
    let hidden = raw
        .nodes
        .into_iter()
        .map(|n| match Activation::from_name(&n.activation) {
            Some(activation) => Ok(HiddenNode {
                id: n.id,
                activation,
            }),
            None => Err(CppnError::UnknownActivation {
                node: n.id,
                name: n.activation,
            }),
        })
        .collect::<Result<Vec<_>, _>>()?;
    CppnGenome::new(hidden, raw.links)
}
