//! The plan's index newtypes (nodes, edges, gates, slots, actuators, behaviours) and what an
//! actuator drives: below the plan, the gate program and the evaluation order, which all
//! name them.

use crate::check::model::Side;
use crate::nodes::Binding;

/// Index of a node in [`Plan::nodes`](crate::compile::plan::Plan::nodes) (its position in the
/// evaluation order): the catalogue's, so that a small kind's slot can name its inputs.
pub use crate::nodes::slot::NodeId;

/// Index of an edge in [`Plan::edges`](crate::compile::plan::Plan::edges).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct EdgeId(pub u32);

/// Index of a gate in [`Plan::gates`](crate::compile::plan::Plan::gates): one (instance, actuator) pair whose edges selection
/// switches on or off.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct GateId(pub u16);

impl GateId {
    /// Marks an edge that always drives (no owner, or not into an actuator).
    pub const NONE: GateId = GateId(u16::MAX);
}

/// Index of a stateful slot in [`Plan::slots`](crate::compile::plan::Plan::slots).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct SlotId(pub u32);

/// Index of an actuator in [`Plan::actuators`](crate::compile::plan::Plan::actuators).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ActuatorId(pub u16);

/// Index of a top-level selection entry in [`Plan::behaviours`](crate::compile::plan::Plan::behaviours) (what traces record).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct BehaviourId(pub u16);

/// What an actuator drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ActuatorKind {
    Wheel(Side),
    Broadcast,
}

impl ActuatorKind {
    /// The device binding, for names.
    pub fn binding(self) -> Binding {
        match self {
            ActuatorKind::Wheel(s) => Binding::Wheel(s),
            ActuatorKind::Broadcast => Binding::Broadcast,
        }
    }
}
