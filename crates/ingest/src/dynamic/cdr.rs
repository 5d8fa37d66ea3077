//! Reading a CDR (XCDR1) message body along a parsed layout: each primitive
//! aligned to its size from the body's start, strings and sequences behind a
//! 4-byte count. Every length is checked against the bytes left, so a cut or
//! lying message is an error, never a panic or a huge allocation.

use super::{Arity, Field, Kind, MAX_DEPTH, Prim, Value};

/// A CDR (XCDR1) body being read: alignment counts from its start.
pub(super) struct Cursor<'b> {
    pub bytes: &'b [u8],
    pub at: usize,
    pub little: bool,
}

impl Cursor<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], String> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len());
        let Some(end) = end else {
            return Err(format!(
                "the message ends at byte {} where {n} more were due",
                self.bytes.len()
            ));
        };
        let out = &self.bytes[self.at..end];
        self.at = end;
        Ok(out)
    }

    fn align(&mut self, n: usize) -> Result<(), String> {
        let pad = (n - self.at % n) % n;
        self.take(pad).map(|_| ())
    }

    fn u32(&mut self) -> Result<u32, String> {
        self.align(4)?;
        let b: [u8; 4] = self.take(4)?.try_into().map_err(|_| "4 bytes")?;
        Ok(if self.little {
            u32::from_le_bytes(b)
        } else {
            u32::from_be_bytes(b)
        })
    }

    fn prim(&mut self, p: Prim) -> Result<f64, String> {
        let n = p.size();
        self.align(n)?;
        let little = self.little;
        let raw = self.take(n)?;
        let mut b = [0u8; 8];
        if little {
            b[..n].copy_from_slice(raw);
        } else {
            for (k, v) in raw.iter().rev().enumerate() {
                b[k] = *v;
            }
        }
        // The bytes in little-endian order from here on.
        Ok(match p {
            Prim::Bool | Prim::U8 => f64::from(b[0]),
            Prim::I8 => f64::from(b[0] as i8),
            Prim::I16 => f64::from(i16::from_le_bytes([b[0], b[1]])),
            Prim::U16 => f64::from(u16::from_le_bytes([b[0], b[1]])),
            Prim::I32 => f64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Prim::U32 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Prim::F32 => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Prim::I64 => i64::from_le_bytes(b) as f64,
            Prim::U64 => u64::from_le_bytes(b) as f64,
            Prim::F64 => f64::from_le_bytes(b),
        })
    }

    fn text(&mut self) -> Result<String, String> {
        let n = self.u32()? as usize;
        let raw = self.take(n)?;
        let raw = raw.strip_suffix(&[0]).unwrap_or(raw);
        String::from_utf8(raw.to_vec()).map_err(|_| "a string that is not UTF-8".to_string())
    }

    fn one(&mut self, types: &[Vec<Field>], kind: Kind, depth: usize) -> Result<Value, String> {
        match kind {
            Kind::Prim(p) => self.prim(p).map(Value::Number),
            Kind::Text => self.text().map(Value::Text),
            Kind::Record(k) => self.record(types, k, depth + 1),
        }
    }

    pub(super) fn record(
        &mut self,
        types: &[Vec<Field>],
        k: usize,
        depth: usize,
    ) -> Result<Value, String> {
        if depth > MAX_DEPTH {
            return Err("types nested too deep".into());
        }
        let mut out = Vec::with_capacity(types[k].len());
        for f in &types[k] {
            let v = match f.arity {
                Arity::One => self.one(types, f.kind, depth)?,
                Arity::Fixed(_) | Arity::Sequence => {
                    let n = match f.arity {
                        Arity::Fixed(n) => n,
                        _ => self.u32()? as usize,
                    };
                    // Every element takes a byte at least (but a record
                    // without fields, which holds no pose).
                    let empty = matches!(f.kind, Kind::Record(r) if types[r].is_empty());
                    if n > self.bytes.len().saturating_sub(self.at) && !empty {
                        return Err(format!(
                            "field `{}` claims {n} elements, more than the message holds",
                            f.name
                        ));
                    }
                    let mut items = Vec::with_capacity(n.min(4096));
                    for _ in 0..n {
                        items.push(self.one(types, f.kind, depth)?);
                    }
                    Value::List(items)
                }
            };
            out.push(v);
        }
        Ok(Value::Record(out))
    }
}
