//! L-system genome files:
//! `{"grammar": {"C": ["C", "add_front", "B", "move_front"], "B": [...], "BV": [...], "AJ1": [...],
//! "AJ2": [...]}, "cppn": {"nodes": [...], "links": [...]}}`.

use super::LSystemGenome;
use super::error::LSystemError;
use super::grammar::{Grammar, Symbol};
use crate::cppn::CppnGenome;
use serde_json::{Map, Value};

/// A grammar as a JSON object, one key per module symbol.
pub fn grammar_to_value(g: &Grammar) -> Value {
    let mut obj = Map::new();
    for (m, rule) in g.rules() {
        let symbols = rule.iter().map(|s| Value::from(s.name())).collect();
        obj.insert(m.name().to_string(), Value::Array(symbols));
    }
    Value::Object(obj)
}

/// A grammar from a JSON object of rules; every problem is a typed [`LSystemError`].
pub fn grammar_from_value(value: &Value) -> Result<Grammar, LSystemError> {
    let obj = value.as_object().ok_or_else(|| {
        LSystemError::Json("the grammar must be an object of rules, e.g. {\"C\": [\"C\"]}".into())
    })?;
    let mut rules = Vec::with_capacity(obj.len());
    for (key, body) in obj {
        let symbol = match Symbol::from_name(key) {
            Some(Symbol::Module(m)) => m,
            Some(_) => {
                return Err(LSystemError::RuleForNonModule {
                    symbol: key.clone(),
                });
            }
            None => {
                return Err(LSystemError::UnknownSymbol {
                    rule: "(left-hand side)".into(),
                    position: 0,
                    symbol: key.clone(),
                });
            }
        };
        let items = body.as_array().ok_or_else(|| {
            LSystemError::Json(format!("rule {key} must be an array of symbol names"))
        })?;
        let rule = items
            .iter()
            .enumerate()
            .map(|(position, v)| {
                v.as_str()
                    .and_then(Symbol::from_name)
                    .ok_or_else(|| LSystemError::UnknownSymbol {
                        rule: key.clone(),
                        position,
                        symbol: v.to_string(),
                    })
            })
            .collect::<Result<Vec<_>, _>>()?;
        rules.push((symbol, rule));
    }
    Grammar::from_rules(rules)
}

/// The genome as a JSON value.
pub fn to_value(g: &LSystemGenome) -> Value {
    let mut obj = Map::new();
    obj.insert("grammar".into(), grammar_to_value(&g.grammar));
    obj.insert("cppn".into(), g.cppn.to_value());
    Value::Object(obj)
}

/// The genome from a JSON value: exactly the keys `grammar` and `cppn`, both checked.
pub fn from_value(value: &Value) -> Result<LSystemGenome, LSystemError> {
    let obj = value
        .as_object()
        .ok_or_else(|| LSystemError::Json("the genome must be an object".into()))?;
    if let Some(k) = obj.keys().find(|k| *k != "grammar" && *k != "cppn") {
        return Err(LSystemError::Json(format!(
            "unknown key {k:?} (expected grammar, cppn)"
        )));
    }
    let grammar = obj
        .get("grammar")
        .ok_or_else(|| LSystemError::Json("missing key \"grammar\"".into()))?;
    let cppn = obj
        .get("cppn")
        .ok_or_else(|| LSystemError::Json("missing key \"cppn\"".into()))?;
    Ok(LSystemGenome {
        grammar: grammar_from_value(grammar)?,
        cppn: CppnGenome::from_value(cppn)?,
    })
}

/// The genome as pretty-printed JSON.
pub fn to_json(g: &LSystemGenome) -> String {
    serde_json::to_string_pretty(&to_value(g)).unwrap_or_default()
}

/// The genome from JSON text.
pub fn from_json(text: &str) -> Result<LSystemGenome, LSystemError> {
    let value: Value = serde_json::from_str(text).map_err(|e| LSystemError::Json(e.to_string()))?;
    from_value(&value)
}
