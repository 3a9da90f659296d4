//! JSON views of the messages, for the MCAP recorder and for reading records back:
//! each message lists its fields once (in [`crate::bus_message!`]) and gets a JSON
//! schema and a JSON object from that list.

use serde_json::{json, Map, Value};

/// A field type that has a JSON form.
pub trait JsonField {
    /// The JSON-schema fragment describing the type.
    fn schema() -> Value;
    /// The value as JSON.
    fn to_json(&self) -> Value;
    /// The value from JSON, if it has the right shape.
    fn from_json(value: &Value) -> Option<Self>
    where
        Self: Sized;
}

macro_rules! json_integer {
    ($($t:ty),*) => {$(
        impl JsonField for $t {
            fn schema() -> Value { json!({"type": "integer"}) }
            fn to_json(&self) -> Value { json!(self) }
            fn from_json(value: &Value) -> Option<Self> {
                value.as_u64().and_then(|v| <$t>::try_from(v).ok())
            }
        }
    )*};
}
json_integer!(u8, u32, u64);

impl JsonField for f64 {
    fn schema() -> Value {
        // NaN and infinities are written as null.
        json!({"type": ["number", "null"]})
    }
    fn to_json(&self) -> Value {
        // JSON has no NaN/inf: those are written as null (and read back as NaN).
        serde_json::Number::from_f64(*self).map_or(Value::Null, Value::Number)
    }
    fn from_json(value: &Value) -> Option<Self> {
        match value {
            Value::Null => Some(f64::NAN),
            v => v.as_f64(),
        }
    }
}

impl<T: JsonField + Copy + Default, const N: usize> JsonField for [T; N] {
    fn schema() -> Value {
        json!({"type": "array", "items": T::schema(), "maxItems": N})
    }
    fn to_json(&self) -> Value {
        Value::Array(self.iter().map(JsonField::to_json).collect())
    }
    fn from_json(value: &Value) -> Option<Self> {
        let items = value.as_array()?;
        if items.len() > N {
            return None;
        }
        let mut out = [T::default(); N];
        for (slot, item) in out.iter_mut().zip(items) {
            *slot = T::from_json(item)?;
        }
        Some(out)
    }
}

/// A message with a JSON schema and a JSON form (field names as in the struct).
pub trait Schema: Sized {
    /// The wire/schema type name, e.g. `granhop.RobotState`.
    const TYPE_NAME: &'static str;
    /// A JSON schema (draft 2020-12) of the JSON form.
    fn json_schema() -> Value;
    /// The message as a JSON object.
    fn to_json(&self) -> Value;
    /// The message from a JSON object written by [`Schema::to_json`].
    fn from_json(value: &Value) -> Option<Self>;
}

/// Builds the schema object from `(name, schema, description)` triples.
pub fn object_schema(title: &str, fields: &[(&str, Value, &str)]) -> Value {
    let mut properties = Map::new();
    for (name, schema, description) in fields {
        let mut s = schema.clone();
        if let Some(o) = s.as_object_mut() {
            o.insert("description".into(), json!(description.trim()));
        }
        properties.insert((*name).into(), s);
    }
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": title,
        "type": "object",
        "properties": properties,
    })
}
