//! Python values to JSON values and back, strictly: nothing is coerced (a bool is not a
//! number, a string is not a number), NaN and ∞ are refused where they are met, every
//! error names the path of the value (`ball.velocity[1]`), and the size is capped.

use numpy::{PyArrayDescrMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::{Map, Number, Value};

/// The most values (numbers, strings, list items, ...) one input may hold: a scenario with
/// the longest accepted track is about 10^4; a batch of the most records about 10^7.
pub const MAX_VALUES: usize = 20_000_000;

/// Why a value could not be converted: the path and what is wrong.
#[derive(Debug, Clone)]
pub struct Bad {
    /// Path of the value, e.g. `ball.velocity[1]` (empty: the whole input).
    pub path: String,
    /// What is wrong.
    pub reason: String,
}

impl Bad {
    /// The message: `path: reason`.
    pub fn message(&self) -> String {
        if self.path.is_empty() {
            self.reason.clone()
        } else {
            format!("{}: {}", self.path, self.reason)
        }
    }
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_owned()
    } else {
        format!("{path}.{key}")
    }
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

/// Converts a Python value (dict, list, tuple, str, int, float, bool, None, numpy array or
/// scalar of a numeric dtype) to JSON.
pub fn to_value(obj: &Bound<'_, PyAny>) -> Result<Value, Bad> {
    let mut budget = MAX_VALUES;
    convert(obj, "", &mut budget, 0)
}

fn bad(path: &str, reason: impl Into<String>) -> Bad {
    Bad {
        path: path.to_owned(),
        reason: reason.into(),
    }
}

fn convert(
    obj: &Bound<'_, PyAny>,
    path: &str,
    budget: &mut usize,
    depth: usize,
) -> Result<Value, Bad> {
    if depth > 64 {
        return Err(bad(path, "nested more than 64 levels deep"));
    }
    if *budget == 0 {
        return Err(bad(
            path,
            format!("the input holds more than {MAX_VALUES} values"),
        ));
    }
    *budget -= 1;
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if obj.is_instance_of::<PyInt>() {
        if let Ok(i) = obj.extract::<i64>() {
            return Ok(Value::Number(i.into()));
        }
        if let Ok(u) = obj.extract::<u64>() {
            return Ok(Value::Number(u.into()));
        }
        return Err(bad(path, "an integer beyond the 64-bit range"));
    }
    if obj.is_instance_of::<PyFloat>() {
        let x: f64 = obj
            .extract()
            .map_err(|e| bad(path, format!("not a float: {e}")))?;
        return Number::from_f64(x)
            .map(Value::Number)
            .ok_or_else(|| bad(path, format!("{x} is not a finite number")));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return s
            .to_cow()
            .map(|s| Value::String(s.into_owned()))
            .map_err(|e| bad(path, format!("not UTF-8 text: {e}")));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut m = Map::new();
        for (k, v) in d.iter() {
            let key = k
                .cast::<PyString>()
                .map_err(|_| {
                    bad(
                        path,
                        format!("a key of type {} (keys must be strings)", type_name(&k)),
                    )
                })?
                .to_cow()
                .map_err(|e| bad(path, format!("a key that is not UTF-8: {e}")))?
                .into_owned();
            let value = convert(&v, &join(path, &key), budget, depth + 1)?;
            m.insert(key, value);
        }
        return Ok(Value::Object(m));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let n = obj.len().map_err(|e| bad(path, e.to_string()))?;
        if n > *budget {
            return Err(bad(
                path,
                format!("{n} items: the input holds more than {MAX_VALUES} values"),
            ));
        }
        let mut out = Vec::with_capacity(n);
        for (i, item) in obj
            .try_iter()
            .map_err(|e| bad(path, e.to_string()))?
            .enumerate()
        {
            let item = item.map_err(|e| bad(path, e.to_string()))?;
            out.push(convert(&item, &format!("{path}[{i}]"), budget, depth + 1)?);
        }
        return Ok(Value::Array(out));
    }
    if let Ok(a) = obj.cast::<PyUntypedArray>() {
        let kind = a.dtype().kind();
        if !matches!(kind, b'f' | b'i' | b'u') {
            return Err(bad(
                path,
                format!(
                    "a numpy array of dtype {} (numbers only: float or integer)",
                    a.dtype()
                ),
            ));
        }
        if a.len() > *budget {
            return Err(bad(
                path,
                format!(
                    "an array of {} values: the input holds more than {MAX_VALUES}",
                    a.len()
                ),
            ));
        }
        let list = a
            .call_method0("tolist")
            .map_err(|e| bad(path, e.to_string()))?;
        return convert(&list, path, budget, depth + 1);
    }
    if is_numpy_number(obj) {
        let item = obj
            .call_method0("item")
            .map_err(|e| bad(path, e.to_string()))?;
        return convert(&item, path, budget, depth + 1);
    }
    Err(bad(
        path,
        format!(
            "a value of type {} (expected a number, string, bool, None, list, tuple, dict or numpy array)",
            type_name(obj)
        ),
    ))
}

/// A numpy scalar of a numeric dtype (np.float32, np.int64, ...; np.float64 is a float).
fn is_numpy_number(obj: &Bound<'_, PyAny>) -> bool {
    let py = obj.py();
    let Ok(np) = py.import("numpy") else {
        return false;
    };
    let is = |name: &str| {
        np.getattr(name)
            .and_then(|t| obj.is_instance(&t))
            .unwrap_or(false)
    };
    is("number") && !is("complexfloating")
}

/// Converts JSON to Python (objects to dicts, arrays to lists, numbers to int or float).
pub fn to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else {
                PyFloat::new(py, n.as_f64().unwrap_or(f64::NAN)).into_any()
            }
        }
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// An n×3 float array (or a list of triples) as rows; `name` for the messages.
pub fn rows3(obj: &Bound<'_, PyAny>, name: &str, max: usize) -> Result<Vec<[f64; 3]>, Bad> {
    let v = to_value(obj).map_err(|b| Bad {
        path: join(name, &b.path),
        reason: b.reason,
    })?;
    let Value::Array(items) = v else {
        return Err(bad(name, "expected an (n, 3) array of numbers"));
    };
    if items.len() > max {
        return Err(bad(
            name,
            format!("{} rows; at most {max} are accepted", items.len()),
        ));
    }
    items
        .iter()
        .enumerate()
        .map(|(i, row)| {
            let p = format!("{name}[{i}]");
            let Value::Array(xs) = row else {
                return Err(bad(&p, "expected a row of 3 numbers"));
            };
            if xs.len() != 3 {
                return Err(bad(&p, format!("{} values; expected 3", xs.len())));
            }
            let mut out = [0.0; 3];
            for (k, x) in xs.iter().enumerate() {
                out[k] = number(x, &format!("{p}[{k}]"))?;
            }
            Ok(out)
        })
        .collect()
}

/// A 1-d float array (or a list of numbers).
pub fn vector(obj: &Bound<'_, PyAny>, name: &str, max: usize) -> Result<Vec<f64>, Bad> {
    let v = to_value(obj).map_err(|b| Bad {
        path: join(name, &b.path),
        reason: b.reason,
    })?;
    let Value::Array(items) = v else {
        return Err(bad(name, "expected a 1-d array of numbers"));
    };
    if items.len() > max {
        return Err(bad(
            name,
            format!("{} values; at most {max} are accepted", items.len()),
        ));
    }
    items
        .iter()
        .enumerate()
        .map(|(i, x)| number(x, &format!("{name}[{i}]")))
        .collect()
}

/// Exactly 3 numbers.
pub fn triple(obj: &Bound<'_, PyAny>, name: &str) -> Result<[f64; 3], Bad> {
    let v = vector(obj, name, 3)?;
    <[f64; 3]>::try_from(v.as_slice())
        .map_err(|_| bad(name, format!("{} values; expected 3", v.len())))
}

/// A finite number (not a bool).
pub fn number(x: &Value, path: &str) -> Result<f64, Bad> {
    match x {
        Value::Number(n) => n
            .as_f64()
            .filter(|x| x.is_finite())
            .ok_or_else(|| bad(path, format!("{n} is not a finite number"))),
        other => Err(bad(path, format!("{other} is not a number"))),
    }
}

/// A finite float argument (int or float; not a bool, not a string).
pub fn scalar(obj: &Bound<'_, PyAny>, name: &str) -> Result<f64, Bad> {
    let v = to_value(obj).map_err(|b| Bad {
        path: join(name, &b.path),
        reason: b.reason,
    })?;
    number(&v, name)
}

/// A non-negative integer argument (not a bool, not a float).
pub fn count(obj: &Bound<'_, PyAny>, name: &str) -> Result<u64, Bad> {
    if (obj.is_instance_of::<PyBool>() || !obj.is_instance_of::<PyInt>()) && !is_numpy_integer(obj)
    {
        return Err(bad(
            name,
            format!("a value of type {} (expected an integer)", type_name(obj)),
        ));
    }
    obj.extract::<u64>()
        .map_err(|_| bad(name, format!("{} is not an integer in 0..2^64", repr(obj))))
}

fn is_numpy_integer(obj: &Bound<'_, PyAny>) -> bool {
    let py = obj.py();
    py.import("numpy")
        .and_then(|np| np.getattr("integer"))
        .and_then(|t| obj.is_instance(&t))
        .unwrap_or(false)
}

/// A short `repr` of a value for messages.
pub fn repr(obj: &Bound<'_, PyAny>) -> String {
    let r = obj
        .repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| "?".into());
    if r.chars().count() > 60 {
        format!("{}...", r.chars().take(57).collect::<String>())
    } else {
        r
    }
}
