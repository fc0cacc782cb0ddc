//! FMU states (`fmi2GetFMUstate` & co.): a copy of the model plus the wrapper's own state,
//! and its versioned byte format.
//!
//! Serialised layout, all integers and floats little-endian:
//!
//! | bytes | field |
//! |---|---|
//! | 8 | magic `b"DLSTFMU\0"` |
//! | 4 | format version, u32 (= [`FORMAT_VERSION`]) |
//! | 4 + n | GUID: length u32, then its n UTF-8 bytes |
//! | 1 | state machine state ([`State::code`]) |
//! | 8 | time, f64 (next expected communication point) |
//! | 8 | last successful time, f64 |
//! | 1 + 8 | stop time defined (0/1), stop time f64 (0 if undefined) |
//! | 1 | `fmi2SetupExperiment` called (0/1) |
//! | 8 + m | model payload: length u64, then the m bytes of [`Model::serialize`] |
//! | 16 | checksum, u128: FNV-1a ([`Fnv1a`]) of every byte before it |
//!
//! Reading checks the magic and the version first (so a foreign or older state gets that
//! message), then the checksum, then every field and the exact total length, so a truncated,
//! extended, corrupted or foreign byte vector is an error with a message, never a panic or an
//! out-of-bounds read. FNV-1a detects every change confined to one byte (its docs say why),
//! so every single-byte corruption is refused; it is no signature: whoever writes a state on
//! purpose can write its checksum too, and can set every parameter through the API anyway.

use super::bytes::Reader;
use super::state::State;
use super::Model;
use model_description::Fnv1a;
use std::path::PathBuf;

pub const MAGIC: &[u8; 8] = b"DLSTFMU\0";
/// Bump when the layout above changes; old byte vectors are then refused, not misread.
pub const FORMAT_VERSION: u32 = 3;

/// Bytes of the checksum at the end.
pub const CHECKSUM_BYTES: usize = 16;

/// The checksum of `body`, the bytes before it.
pub fn checksum(body: &[u8]) -> [u8; CHECKSUM_BYTES] {
    Fnv1a::new().update(body).digest().to_le_bytes()
}

/// Writes the checksum of `bytes` anew over its last [`CHECKSUM_BYTES`] (if it has that many):
/// what a deliberate edit of a state needs, so that tests and the fuzzer reach the checks
/// behind the checksum.
pub fn reseal(bytes: &mut [u8]) {
    if let Some(n) = bytes.len().checked_sub(CHECKSUM_BYTES) {
        let sum = checksum(&bytes[..n]);
        bytes[n..].copy_from_slice(&sum);
    }
}

/// Bytes of the magic and the version, read before the checksum.
const HEADER: usize = MAGIC.len() + 4;

/// What a serialised FMU state is called in messages.
const CONTEXT: &str = "serialised FMU state";

/// The wrapper's part of an FMU state: where the state machine is and the experiment's clock.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Phase {
    pub state: State,
    /// The communication point the next `fmi2DoStep` must start from.
    pub time: f64,
    /// End of the last step that completed (`fmi2LastSuccessfulTime`).
    pub last_successful_time: f64,
    pub stop_time: Option<f64>,
    /// `fmi2SetupExperiment` has been called since instantiation or reset.
    pub experiment_set: bool,
}

impl Default for Phase {
    /// The phase right after `fmi2Instantiate` or `fmi2Reset`.
    fn default() -> Phase {
        Phase {
            state: State::Instantiated,
            time: 0.0,
            last_successful_time: 0.0,
            stop_time: None,
            experiment_set: false,
        }
    }
}

/// What an `fmi2FMUstate` points to.
#[derive(Clone)]
pub struct Snapshot<M> {
    pub phase: Phase,
    pub model: M,
}

impl<M: Model> Snapshot<M> {
    /// The serialised form (layout in the module docs).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut payload = Vec::new();
        self.model.serialize(&mut payload);
        let guid = M::guid().as_bytes();
        let p = &self.phase;
        let mut out = Vec::with_capacity(64 + CHECKSUM_BYTES + guid.len() + payload.len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&(guid.len() as u32).to_le_bytes());
        out.extend_from_slice(guid);
        out.push(p.state.code());
        out.extend_from_slice(&p.time.to_le_bytes());
        out.extend_from_slice(&p.last_successful_time.to_le_bytes());
        out.push(u8::from(p.stop_time.is_some()));
        out.extend_from_slice(&p.stop_time.unwrap_or(0.0).to_le_bytes());
        out.push(u8::from(p.experiment_set));
        out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        out.extend_from_slice(&payload);
        let sum = checksum(&out);
        out.extend_from_slice(&sum);
        out
    }

    /// Read what [`Snapshot::to_bytes`] wrote, for this model's GUID and format version.
    pub fn from_bytes(bytes: &[u8], resources: Option<PathBuf>) -> Result<Snapshot<M>, String> {
        let mut r = Reader::new(bytes, CONTEXT);
        if r.take(MAGIC.len(), "magic")? != MAGIC {
            return Err("not a serialised FMU state of this FMU (wrong magic bytes)".into());
        }
        let version = r.u32("format version")?;
        if version != FORMAT_VERSION {
            let expected = FORMAT_VERSION;
            return Err(format!("serialised FMU state has format version {version}, not {expected}"));
        }
        let Some(body_len) = bytes.len().checked_sub(CHECKSUM_BYTES).filter(|&n| n >= HEADER) else {
            return Err(format!("{CONTEXT} is truncated: {} bytes, too short for its checksum", bytes.len()));
        };
        let (body, sum) = bytes.split_at(body_len);
        if checksum(body) != sum {
            return Err(format!(
                "{CONTEXT} is corrupted or truncated: its checksum does not match its {} bytes (changed, cut or \
                 damaged after it was written)",
                bytes.len()
            ));
        }
        let mut r = Reader::new(&body[HEADER..], CONTEXT);
        let guid_len = r.u32("GUID length")? as usize;
        let guid = r.take(guid_len, "GUID")?;
        if guid != M::guid().as_bytes() {
            let guid = String::from_utf8_lossy(guid);
            return Err(format!("serialised FMU state is for GUID '{guid}', this FMU is '{}'", M::guid()));
        }
        let code = r.u8("state")?;
        let state = State::from_code(code).ok_or_else(|| format!("invalid state code {code}"))?;
        let time = r.finite("time")?;
        let last_successful_time = r.finite("last successful time")?;
        let stop_defined = r.flag("stop time defined")?;
        let stop = r.finite("stop time")?;
        let experiment_set = r.flag("experiment set")?;
        let payload = r.block("model payload")?;
        r.finish()?;
        let model = M::deserialize(payload, resources).map_err(|e| format!("model state: {e}"))?;
        let stop_time = stop_defined.then_some(stop);
        Ok(Snapshot { phase: Phase { state, time, last_successful_time, stop_time, experiment_set }, model })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi::mock::Mock;

    fn snapshot() -> Snapshot<Mock> {
        let mut model = Mock::new(None);
        model.x = 1.25;
        model.name = "café".into();
        let phase = Phase {
            state: State::StepComplete,
            time: 0.5,
            last_successful_time: 0.5,
            stop_time: Some(2.0),
            experiment_set: true,
        };
        Snapshot { phase, model }
    }

    fn read(bytes: &[u8]) -> Result<Snapshot<Mock>, String> {
        Snapshot::<Mock>::from_bytes(bytes, None)
    }

    #[test]
    fn round_trip_restores_phase_and_model() {
        let s = snapshot();
        let back = read(&s.to_bytes()).unwrap();
        assert_eq!(back.phase, s.phase);
        assert_eq!(back.model, s.model);
        let fresh = Snapshot { phase: Phase::default(), model: Mock::new(None) };
        assert_eq!(read(&fresh.to_bytes()).unwrap().phase, Phase::default());
    }

    #[test]
    fn layout_starts_with_magic_version_and_guid() {
        let b = snapshot().to_bytes();
        assert_eq!(&b[..8], MAGIC);
        assert_eq!(&b[8..12], &FORMAT_VERSION.to_le_bytes());
        let n = Mock::guid().len();
        assert_eq!(&b[12..16], &(n as u32).to_le_bytes());
        assert_eq!(&b[16..16 + n], Mock::guid().as_bytes());
        assert_eq!(b[16 + n], State::StepComplete.code());
    }

    fn rejected(bytes: &[u8], needle: &str) {
        let err = read(bytes).err().unwrap_or_else(|| panic!("accepted, expected '{needle}'"));
        assert!(err.contains(needle), "'{err}' should mention '{needle}'");
    }

    #[test]
    fn every_truncation_is_rejected() {
        let b = snapshot().to_bytes();
        for n in 0..b.len() {
            assert!(read(&b[..n]).is_err(), "prefix of {n} bytes accepted");
        }
    }

    #[test]
    fn extended_bytes_are_rejected() {
        let mut b = snapshot().to_bytes();
        b.push(0);
        rejected(&b, "checksum does not match");
        // An extra byte before the checksum, sealed: the layout's end is checked too.
        b.insert(b.len() - 1 - CHECKSUM_BYTES, 0);
        b.pop();
        reseal(&mut b);
        rejected(&b, "1 bytes after its end");
    }

    /// Every change of one byte to any other value, checksum bytes included, is refused; the
    /// magic and version with their own messages, the rest by the checksum.
    #[test]
    fn every_single_byte_change_is_rejected() {
        let b = snapshot().to_bytes();
        for i in 0..b.len() {
            for mask in 1..=255u8 {
                let mut c = b.clone();
                c[i] ^= mask;
                let err = read(&c).err().unwrap_or_else(|| panic!("byte {i} ^ {mask:#04x} accepted"));
                let expected = match i {
                    0..8 => "magic",
                    8..12 => "format version",
                    _ => "checksum does not match",
                };
                assert!(err.contains(expected), "byte {i}: '{err}' should mention '{expected}'");
            }
        }
    }

    #[test]
    fn wrong_magic_version_guid_and_fields_are_rejected() {
        let b = snapshot().to_bytes();
        let n = Mock::guid().len();
        let at = 16 + n; // state byte
        let patch = |i: usize, v: &[u8]| {
            let mut c = b.clone();
            c[i..i + v.len()].copy_from_slice(v);
            reseal(&mut c);
            c
        };
        rejected(&patch(0, b"X"), "magic");
        rejected(&patch(8, &1u32.to_le_bytes()), &format!("format version 1, not {FORMAT_VERSION}"));
        rejected(&patch(16, b"Z"), "GUID");
        rejected(&patch(12, &(n as u32 - 1).to_le_bytes()), "GUID");
        rejected(&patch(12, &u32::MAX.to_le_bytes()), "truncated");
        rejected(&patch(at, &[0]), "invalid state code 0");
        rejected(&patch(at + 1, &f64::NAN.to_le_bytes()), "time is not finite");
        rejected(&patch(at + 17, &[2]), "flag is 2");
        rejected(&patch(at + 27, &u64::MAX.to_le_bytes()), "payload");
        rejected(&patch(at + 27, &0u64.to_le_bytes()), "bytes after its end");
        rejected(&b[..20], "too short for its checksum");
    }

    #[test]
    fn random_bytes_are_rejected_without_panicking() {
        // A fixed xorshift sequence: deterministic, no dev-dependency needed.
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        for len in 0..300 {
            let bytes: Vec<u8> = (0..len)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    x as u8
                })
                .collect();
            assert!(read(&bytes).is_err());
        }
        // Also random bytes behind a valid magic and version.
        let mut b = MAGIC.to_vec();
        b.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        b.extend_from_slice(&[0xAB; 40]);
        assert!(read(&b).is_err());
    }
}
