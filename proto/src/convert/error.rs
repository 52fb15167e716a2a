//! Why a message cannot become a domain value.

use evaluation::SettingsError;
use robot::BodyError;
use thiserror::Error;

/// A proto message that does not describe a valid domain value; every variant names the problem and,
/// for a module, where it sits (`core.back.front`).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ConvertError {
    /// A required message field is absent.
    #[error("missing {0}")]
    Missing(&'static str),
    /// A module kind outside the enum (or `MODULE_KIND_UNSPECIFIED`).
    #[error("{path}: unknown module kind {value} (expected core, brick or joint)")]
    UnknownKind {
        /// The module's path.
        path: String,
        /// The raw enum value.
        value: i32,
    },
    /// A slot outside the enum (or `SLOT_UNSPECIFIED`).
    #[error("{path}: unknown slot {value}")]
    UnknownSlot {
        /// The parent module's path.
        path: String,
        /// The raw enum value.
        value: i32,
    },
    /// A slot that this kind of module does not have.
    #[error(
        "{path}: a {kind} has no {slot} slot (a core has front/left/right/back, a brick front/left/right, a joint front)"
    )]
    NoSuchSlot {
        /// The parent module's path.
        path: String,
        /// The parent's kind.
        kind: robot::ModuleKind,
        /// The slot asked for.
        slot: robot::Slot,
    },
    /// Two attachments to the same slot of one module.
    #[error("{path}: duplicate slot {slot}")]
    DuplicateSlot {
        /// The parent module's path.
        path: String,
        /// The slot given twice.
        slot: robot::Slot,
    },
    /// The list of modules is empty.
    #[error("{0}: the module list is empty, it must start with the core")]
    NoModules(&'static str),
    /// A module whose parent does not come before it in the list.
    #[error("modules[{index}]: parent {parent} does not come before it")]
    BadParent {
        /// The module's index in the list.
        index: usize,
        /// The parent index as sent.
        parent: u32,
    },
    /// The core (first module) names a parent or a slot.
    #[error("core: the first module hangs from nothing, found parent {parent} and slot {slot}")]
    RootAttached {
        /// The parent index as sent.
        parent: u32,
        /// The raw slot value as sent.
        slot: i32,
    },
    /// A rotation other than 0, 90, 180, 270 degrees.
    #[error("rotation {value} at {path} is not one of 0, 90, 180, 270")]
    BadRotation {
        /// The module's path.
        path: String,
        /// The rotation as sent.
        value: u32,
    },
    /// A core with a non-zero rotation.
    #[error("rotation {value} at {path}: the core has no rotation, it must be 0")]
    CoreRotation {
        /// The core's path.
        path: String,
        /// The rotation as sent.
        value: u32,
    },
    /// The root module is not the core.
    #[error("the root module is a {found}, it must be the core")]
    RootNotCore {
        /// What the root is.
        found: robot::ModuleKind,
    },
    /// A core anywhere but at the root.
    #[error("{path}: a body has exactly one core, found another here")]
    NestedCore {
        /// Where the second core sits.
        path: String,
    },
    /// A tree-genome joint without its genes.
    #[error("{path}: joint without oscillator genes")]
    MissingOscillator {
        /// The joint's path.
        path: String,
    },
    /// Oscillator genes on a module that is not a joint (or on any module of a plain body).
    #[error("{path}: a {kind} carries oscillator genes, {expected}")]
    UnexpectedOscillator {
        /// The module's path.
        path: String,
        /// Its kind.
        kind: robot::ModuleKind,
        /// What is allowed where.
        expected: &'static str,
    },
    /// An oscillator gene outside its range or not finite.
    #[error("{path}: oscillator {gene} = {value} is out of range {range}")]
    BadGene {
        /// The joint's path.
        path: String,
        /// period, phase or amplitude.
        gene: &'static str,
        /// The value as sent.
        value: f64,
        /// The allowed range.
        range: &'static str,
    },
    /// An L-system genome that is not valid (grammar or CPPN); the inner error names the rule, symbol,
    /// node or link.
    #[error("invalid L-system genome: {0}")]
    LSystem(#[from] robot::LSystemError),
    /// A hybrid genome that is not valid (its CPPN; body problems are reported as for any body).
    #[error("invalid hybrid genome: {0}")]
    Hybrid(#[from] robot::HybridError),
    /// The tree does not lay out as a body (collision, too many modules).
    #[error("invalid body: {0}")]
    Body(#[from] BodyError),
    /// A simulation setting outside its sane range.
    #[error("settings.{} = {} is out of range: {}", .0.name, .0.value, .0.expected)]
    Settings(#[from] SettingsError),
    /// A decode setting outside its sane range.
    #[error("decode.max_modules = {value} is out of range: 1 <= max_modules <= {max}")]
    MaxModules {
        /// The value as sent.
        value: u32,
        /// The largest accepted value.
        max: usize,
    },
    /// A decode setting other than the module limit out of its range.
    #[error("{0}")]
    DecodeSetting(#[from] robot::DecodeSettingsError),
    /// An enum value this version does not know.
    #[error("{field}: unknown value {value}")]
    UnknownEnum {
        /// The field.
        field: &'static str,
        /// The raw enum value.
        value: i32,
    },
    /// A number that cannot be what the sender meant (NaN, negative extent, ...).
    #[error("{field} = {value} is not valid: {expected}")]
    BadValue {
        /// The field.
        field: &'static str,
        /// The value as sent.
        value: f64,
        /// What is allowed.
        expected: &'static str,
    },
}
