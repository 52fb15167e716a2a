//! The body file format of docs/conventions.md:
//! `{"module":"core","children":{"left":{"module":"joint","rotation":90,"children":{...}}}}`.
//!
//! Reading goes through `serde_json::Value` so that every problem is reported as a typed [`BodyError`]
//! naming the module's path, rather than as a generic serde message. serde_json's recursion limit bounds
//! the nesting depth, so hostile input cannot overflow the stack.

use super::error::BodyError;
use super::tree::{BodyTree, ModuleKind, Node, path_name};
use crate::grid::{Rotation, Slot};
use serde_json::{Map, Value};

/// Reads a body file.
pub fn from_json(text: &str) -> Result<BodyTree, BodyError> {
    let value: Value = serde_json::from_str(text).map_err(|e| BodyError::Json(e.to_string()))?;
    from_value(&value)
}

/// Reads a body from parsed JSON.
pub fn from_value(value: &Value) -> Result<BodyTree, BodyError> {
    read_tree(value, &mut |_, extra, path| match extra.keys().next() {
        None => Ok(()),
        Some(k) => Err(BodyError::Json(format!(
            "unknown key {k:?} at {path} (expected module, rotation, children)"
        ))),
    })
}

/// Writes a body (or the shape of any tree) as pretty-printed JSON.
pub fn to_json<P>(tree: &Node<P>) -> String {
    // A tree of plain values always serialises.
    serde_json::to_string_pretty(&to_value(tree)).unwrap_or_default()
}

/// A body as a JSON value.
pub fn to_value<P>(tree: &Node<P>) -> Value {
    write_tree(tree, &mut |_, _| {})
}

/// Turns a module's kind, extra keys and path into its payload (see [`read_tree`]).
pub type PayloadReader<'a, P> =
    dyn FnMut(ModuleKind, &Map<String, Value>, &str) -> Result<P, BodyError> + 'a;

/// Adds a module's payload keys to its JSON object (see [`write_tree`]).
pub type PayloadWriter<'a, P> = dyn FnMut(&Node<P>, &mut Map<String, Value>) + 'a;

/// Reads a tree whose modules may carry extra keys; `payload` turns a module's extra keys (everything but
/// `module`, `rotation`, `children`) into its payload and rejects keys it does not know.
pub fn read_tree<P>(
    value: &Value,
    payload: &mut PayloadReader<'_, P>,
) -> Result<Node<P>, BodyError> {
    let node = read_node(value, &mut Vec::new(), payload)?;
    if node.kind != ModuleKind::Core {
        return Err(BodyError::RootNotCore { found: node.kind });
    }
    Ok(node)
}

/// Writes a tree, letting `extra` add payload keys to each module's object.
pub fn write_tree<P>(tree: &Node<P>, extra: &mut PayloadWriter<'_, P>) -> Value {
    let mut obj = Map::new();
    obj.insert("module".into(), Value::from(tree.kind.name()));
    if tree.kind != ModuleKind::Core {
        obj.insert("rotation".into(), Value::from(tree.rotation.degrees()));
    }
    extra(tree, &mut obj);
    let mut kids = Map::new();
    for (slot, child) in tree.children() {
        kids.insert(slot.name().into(), write_tree(child, extra));
    }
    if !kids.is_empty() {
        obj.insert("children".into(), Value::Object(kids));
    }
    Value::Object(obj)
}

fn read_node<P>(
    value: &Value,
    path: &mut Vec<Slot>,
    payload: &mut PayloadReader<'_, P>,
) -> Result<Node<P>, BodyError> {
    let here = path_name(path);
    let obj = value
        .as_object()
        .ok_or_else(|| BodyError::Json(format!("module at {here} is not a JSON object")))?;
    let kind_value = obj
        .get("module")
        .ok_or_else(|| BodyError::Json(format!("module at {here} has no \"module\" key")))?;
    let kind_name = kind_value
        .as_str()
        .ok_or_else(|| BodyError::UnknownModule {
            kind: kind_value.to_string(),
            path: here.clone(),
        })?;
    let kind = ModuleKind::from_name(kind_name).ok_or_else(|| BodyError::UnknownModule {
        kind: kind_name.to_string(),
        path: here.clone(),
    })?;
    let rotation =
        match obj.get("rotation") {
            None => Rotation::R0,
            Some(v) => v.as_i64().and_then(Rotation::from_degrees).ok_or_else(|| {
                BodyError::BadRotation {
                    value: v.to_string(),
                    path: here.clone(),
                }
            })?,
        };
    if kind == ModuleKind::Core && rotation != Rotation::R0 {
        return Err(BodyError::RotationField {
            problem: "the core has no rotation",
            path: here,
        });
    }
    let extra: Map<String, Value> = obj
        .iter()
        .filter(|(k, _)| !matches!(k.as_str(), "module" | "rotation" | "children"))
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    let mut node = Node::new(kind, rotation, payload(kind, &extra, &here)?);
    match obj.get("children") {
        None | Some(Value::Null) => {}
        Some(Value::Object(kids)) => {
            for (name, child) in kids {
                let slot = Slot::from_name(name)
                    .filter(|s| kind.has_slot(*s))
                    .ok_or_else(|| BodyError::NoSuchSlot {
                        kind,
                        slot: name.clone(),
                        path: here.clone(),
                    })?;
                path.push(slot);
                let child = read_node(child, path, payload)?;
                path.pop();
                if child.kind == ModuleKind::Core {
                    let mut p = path.clone();
                    p.push(slot);
                    return Err(BodyError::NestedCore {
                        path: path_name(&p),
                    });
                }
                node.set_child(slot, child);
            }
        }
        Some(_) => {
            return Err(BodyError::Json(format!(
                "\"children\" of {here} must be an object of slot name to module"
            )));
        }
    }
    Ok(node)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_design_example_round_trips() {
        let text = r#"{"module":"core","children":{"left":{"module":"joint","rotation":90,"children":{"front":{"module":"brick","rotation":270}}}}}"#;
        let tree = from_json(text).unwrap();
        assert_eq!(tree.size(), 3);
        let joint = tree.child(Slot::Left).unwrap();
        assert_eq!(joint.kind, ModuleKind::Joint);
        assert_eq!(joint.rotation, Rotation::R90);
        assert_eq!(from_json(&to_json(&tree)).unwrap(), tree);
    }

    fn err(text: &str) -> BodyError {
        from_json(text).unwrap_err()
    }

    #[test]
    fn bad_input_names_the_problem() {
        assert!(matches!(
            err(r#"{"module":"core","children":{"front":{"module":"wheel","rotation":0}}}"#),
            BodyError::UnknownModule { kind, path } if kind == "wheel" && path == "core.front"
        ));
        assert!(matches!(
            err(r#"{"module":"core","children":{"up":{"module":"brick","rotation":0}}}"#),
            BodyError::NoSuchSlot { slot, .. } if slot == "up"
        ));
        assert!(matches!(
            err(r#"{"module":"core","children":{"front":{"module":"joint","rotation":0,"children":{"left":{"module":"brick"}}}}}"#),
            BodyError::NoSuchSlot { kind: ModuleKind::Joint, slot, path } if slot == "left" && path == "core.front"
        ));
        assert!(matches!(
            err(r#"{"module":"core","children":{"front":{"module":"brick","rotation":45}}}"#),
            BodyError::BadRotation { value, .. } if value == "45"
        ));
        assert!(matches!(
            err(r#"{"module":"brick","rotation":0}"#),
            BodyError::RootNotCore { .. }
        ));
        assert!(matches!(
            err(r#"{"module":"core","children":{"front":{"module":"core"}}}"#),
            BodyError::NestedCore { .. }
        ));
        assert!(matches!(
            err(r#"{"module":"core","colour":"red"}"#),
            BodyError::Json(m) if m.contains("colour")
        ));
        assert!(matches!(err("{"), BodyError::Json(_)));
        assert!(matches!(err("[1,2]"), BodyError::Json(_)));
    }

    #[test]
    fn hostile_nesting_is_an_error_not_a_stack_overflow() {
        let mut s = String::new();
        for _ in 0..100_000 {
            s.push_str(r#"{"module":"brick","children":{"front":"#);
        }
        assert!(matches!(err(&s), BodyError::Json(_)));
    }
}
