//! Hybrid genome files: `{"body": <body file>, "cppn": {"nodes": [...], "links": [...]}}`.

use super::{HybridError, HybridGenome};
use crate::cppn::CppnGenome;
use serde_json::{Map, Value};

/// The genome as a JSON value.
pub fn to_value(g: &HybridGenome) -> Value {
    let mut obj = Map::new();
    obj.insert("body".into(), crate::body::to_value(&g.body));
    obj.insert("cppn".into(), g.cppn.to_value());
    Value::Object(obj)
}

/// The genome from a JSON value: exactly the keys `body` and `cppn`, both checked.
pub fn from_value(value: &Value) -> Result<HybridGenome, HybridError> {
    let obj = value
        .as_object()
        .ok_or_else(|| HybridError::Json("the genome must be an object".into()))?;
    if let Some(k) = obj.keys().find(|k| *k != "body" && *k != "cppn") {
        return Err(HybridError::Json(format!(
            "unknown key {k:?} (expected body, cppn)"
        )));
    }
    let body = obj
        .get("body")
        .ok_or_else(|| HybridError::Json("missing key \"body\"".into()))?;
    let cppn = obj
        .get("cppn")
        .ok_or_else(|| HybridError::Json("missing key \"cppn\"".into()))?;
    Ok(HybridGenome {
        body: crate::body::from_value(body)?,
        cppn: CppnGenome::from_value(cppn)?,
    })
}
