//! A run's whole state at one point as one value ([`Snapshot`]), and a checkpoint file's
//! contents ([`Checkpoint`]): the stepper, every element's committed history, the controller,
//! the energy ledger, the impact monitor, the inputs and the rows written. Saving and restoring
//! it is how a checkpoint, an FMU's saved state, a Python pickle and a continuation all work.
//!
//! The bytes are postcard (a compact serde encoding that keeps every `f64` bit for bit),
//! behind a header that names the format version, the kind of record and the model it was
//! taken from (its name and a hash of the model as instantiated), so that restoring into
//! another model or version is refused with a message that says which.

use std::sync::OnceLock;

use integrator::{Adapting, StepperSnapshot};
use serde::{Deserialize, Serialize};

use crate::assembly::Inputs;
use crate::monitor::{MeshRecord, MonitorState};
use crate::{EnergyLedger, Model};

/// The version of the snapshot encoding this build reads and writes; a change to anything a
/// snapshot holds changes it.
pub const SNAPSHOT_FORMAT: u32 = 2;

/// The first bytes of every snapshot and checkpoint: `clnk` in ASCII.
const MAGIC: [u8; 4] = *b"clnk";

/// Why saved bytes could not be restored.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SnapshotError {
    /// The bytes are not a clunk snapshot or checkpoint, or are cut short.
    #[error("not a clunk {expected}: {why}")]
    Decode {
        /// `snapshot` or `checkpoint`.
        expected: &'static str,
        /// What the decoder found.
        why: String,
    },
    /// A snapshot written by another version of the format.
    #[error(
        "a {what} of format version {found}, where this clunk reads version {SNAPSHOT_FORMAT}: \
         resume it with the clunk that wrote it"
    )]
    Format {
        /// `snapshot` or `checkpoint`.
        what: &'static str,
        /// The version in the bytes.
        found: u32,
    },
    /// A snapshot where a checkpoint was expected, or the other way round.
    #[error("a {found}, where a {expected} was expected")]
    Kind {
        /// What the bytes are.
        found: &'static str,
        /// What was expected.
        expected: &'static str,
    },
    /// A snapshot of another model, or of the same file with other numbers.
    #[error(
        "taken from model '{found}' (hash {found_hash:016x}), which is not the model '{model}' \
         (hash {hash:016x}) it is restored into{hint}"
    )]
    Model {
        /// The model the snapshot was taken from.
        found: String,
        /// Its hash.
        found_hash: u64,
        /// The model restored into.
        model: String,
        /// Its hash.
        hash: u64,
        /// `: the same name with other numbers` when the names agree, else empty.
        hint: &'static str,
    },
    /// The snapshot's contents do not fit the assembled system.
    #[error("it does not fit the model: {why}")]
    Mismatch {
        /// What does not fit.
        why: String,
    },
}

/// What kind of record the bytes hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
enum Kind {
    Snapshot,
    Checkpoint,
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Self::Snapshot => "snapshot",
            Self::Checkpoint => "checkpoint",
        }
    }
}

/// The header of every snapshot and checkpoint, decoded before anything else.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Header {
    magic: [u8; 4],
    format: u32,
    kind: Kind,
    /// The model's name.
    model: String,
    /// [`model_hash`] of the model as instantiated.
    hash: u64,
}

/// How far a run has gone, and by which path.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) enum Progress {
    /// At the initial state, nothing observed yet.
    Fresh,
    /// On the fixed grid, past this many grid points.
    Grid(u64),
    /// Adaptive, under this controller.
    Adaptive(Adapting),
    /// Run to its end (or to a failure) by [`crate::Simulation::run`] or
    /// [`crate::Simulation::integrate`].
    Ended,
}

/// The rows a run has written so far: time-history rows, energy-account rows, and the time of
/// the last time-history row.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Written {
    /// Time-history rows written (the header not counted).
    pub history: u64,
    /// Energy-account rows written (the header not counted).
    pub energy: u64,
    /// The time of the last time-history row (s).
    pub last_t: Option<f64>,
}

/// A run's whole state at one point: the stepper's (state, step count, event values, counters,
/// cached factorizations' keys), the adaptive controller's or the grid position, the energy
/// ledger, the impact monitor's totals and episode in progress, the inputs set from outside and
/// the rows written. Its size depends on the model's dimensions alone, never on the run's
/// length; the impact report's completed episodes are a [`Checkpoint`]'s.
///
/// [`crate::Simulation::snapshot`] takes one, [`crate::Simulation::restore`] goes back to it:
/// stepping on from a restored snapshot gives the same numbers, to the bit, as never stopping.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    header: Header,
    pub(crate) stepper: StepperSnapshot,
    pub(crate) progress: Progress,
    pub(crate) ledger: EnergyLedger,
    pub(crate) monitor: MonitorState,
    pub(crate) inputs: Inputs,
    /// The rows written by the run so far.
    pub written: Written,
}

/// A checkpoint file's contents: a [`Snapshot`] and the impact report's lists up to it
/// (completed episodes and contact changes of every mesh), so that a resumed run's report
/// covers the whole run from t = 0.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// The run's state.
    pub snapshot: Snapshot,
    /// Per mesh, the report's lists before the snapshot's point.
    pub records: Vec<MeshRecord>,
}

/// The parts of a snapshot, as [`crate::Simulation`] gathers them.
pub(crate) struct Parts {
    pub(crate) stepper: StepperSnapshot,
    pub(crate) progress: Progress,
    pub(crate) ledger: EnergyLedger,
    pub(crate) monitor: MonitorState,
    pub(crate) inputs: Inputs,
    pub(crate) written: Written,
}

impl Snapshot {
    pub(crate) fn new(model: &Model, hash: u64, parts: Parts) -> Self {
        Self {
            header: Header {
                magic: MAGIC,
                format: SNAPSHOT_FORMAT,
                kind: Kind::Snapshot,
                model: model.name.clone(),
                hash,
            },
            stepper: parts.stepper,
            progress: parts.progress,
            ledger: parts.ledger,
            monitor: parts.monitor,
            inputs: parts.inputs,
            written: parts.written,
        }
    }

    /// The model time of the snapshot (s).
    #[must_use]
    pub fn time(&self) -> f64 {
        self.stepper.state.t
    }

    /// The name of the model it was taken from.
    #[must_use]
    pub fn model_name(&self) -> &str {
        &self.header.model
    }

    /// Refused unless taken from a model with this name and hash.
    pub(crate) fn check_model(&self, model: &str, hash: u64) -> Result<(), SnapshotError> {
        if self.header.hash == hash {
            return Ok(());
        }
        Err(SnapshotError::Model {
            found: self.header.model.clone(),
            found_hash: self.header.hash,
            model: model.to_owned(),
            hash,
            hint: if self.header.model == model {
                ": the same name with other numbers"
            } else {
                ""
            },
        })
    }

    /// The encoded snapshot.
    #[must_use]
    pub fn to_bytes(&self) -> Vec<u8> {
        encode(self)
    }

    /// Decodes a snapshot from [`Snapshot::to_bytes`].
    ///
    /// # Errors
    /// [`SnapshotError::Decode`], [`SnapshotError::Format`] or [`SnapshotError::Kind`].
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, SnapshotError> {
        decode(bytes, Kind::Snapshot)
    }
}

impl Checkpoint {
    /// The encoded checkpoint.
    #[must_use]
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut c = self.clone();
        c.snapshot.header.kind = Kind::Checkpoint;
        encode(&c)
    }

    /// Decodes a checkpoint from [`Checkpoint::to_bytes`].
    ///
    /// # Errors
    /// [`SnapshotError::Decode`], [`SnapshotError::Format`] or [`SnapshotError::Kind`].
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, SnapshotError> {
        let mut c: Self = decode(bytes, Kind::Checkpoint)?;
        c.snapshot.header.kind = Kind::Snapshot;
        Ok(c)
    }
}

fn encode<T: Serialize>(value: &T) -> Vec<u8> {
    // Serializing plain structs of numbers, strings and vectors into a vector cannot fail.
    postcard::to_stdvec(value).unwrap_or_default()
}

fn decode<T: for<'de> Deserialize<'de>>(bytes: &[u8], kind: Kind) -> Result<T, SnapshotError> {
    let expected = kind.name();
    let bad = |e: postcard::Error| SnapshotError::Decode {
        expected,
        why: e.to_string(),
    };
    let (header, _) = postcard::take_from_bytes::<Header>(bytes).map_err(bad)?;
    if header.magic != MAGIC {
        return Err(SnapshotError::Decode {
            expected,
            why: "it does not begin as one".to_owned(),
        });
    }
    if header.format != SNAPSHOT_FORMAT {
        return Err(SnapshotError::Format {
            what: header.kind.name(),
            found: header.format,
        });
    }
    if header.kind != kind {
        return Err(SnapshotError::Kind {
            found: header.kind.name(),
            expected,
        });
    }
    let (value, rest) = postcard::take_from_bytes::<T>(bytes).map_err(bad)?;
    if !rest.is_empty() {
        return Err(SnapshotError::Decode {
            expected,
            why: format!("{} bytes follow its end", rest.len()),
        });
    }
    Ok(value)
}

/// A hash of the model as instantiated: 64-bit FNV-1a (Fowler, Noll and Vo; IETF
/// draft-eastlake-fnv) of its JSON encoding, so that the same file with the same numbers gives
/// the same hash on every platform and any change of a number changes it.
pub(crate) fn model_hash(model: &Model, cell: &OnceLock<u64>) -> u64 {
    *cell.get_or_init(|| {
        const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
        const PRIME: u64 = 0x0100_0000_01b3;
        let json = serde_json::to_vec(model).unwrap_or_default();
        json.iter()
            .fold(OFFSET, |h, &b| (h ^ u64::from(b)).wrapping_mul(PRIME))
    })
}
