//! The events knowledge nodes record during a tick ([`NodeEvent`], read by the trial loop
//! through `PlanController::events`) and their types: the NEAR/FAR meetings of landmark
//! nodes. Below the runtimes (`runtime.rs` and the runtimes' files import it).

/// An event a node recorded during a tick (read through `PlanController::events`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NodeEvent<'a> {
    /// A NEAR/FAR meeting of a landmark node (robot indices, no ground truth).
    Meeting(&'a Meeting),
}

/// Which kind of NEAR/FAR meeting.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum MeetingKind {
    /// Neither robot is on the target: the dominance rule decides, whatever the hop-counts
    /// (the robot holding the other description takes the dominant one when it hears it).
    Robot,
    /// The NEAR robot is on the target: its call for aggregation decides (the FAR robot takes
    /// *near* under either dominance), and the robot on the target neglects the FAR one.
    Target,
}

impl MeetingKind {
    pub fn name(self) -> &'static str {
        match self {
            MeetingKind::Robot => "robot",
            MeetingKind::Target => "target",
        }
    }
}

/// A NEAR/FAR meeting: robot `far`, holding a *far* description, and robot `near`, holding a
/// *near* one (or standing on the target), where one hears the other over range-and-bearing.
/// Recorded by the receiver when it processes the sender's message (step 4), against its
/// description as it stands then, before the message is applied; a pair usually shows up from
/// both sides, and the trial loop counts it once. Not a meeting: messages a robot does not
/// consider because it hears a robot on the target that tick (the other robot records the pair
/// when it hears this one), and two labelled landmarks in view (no second robot).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Meeting {
    pub far: u32,
    pub near: u32,
    /// The FAR robot's hop-count.
    pub hop: u8,
    pub kind: MeetingKind,
}
