//! Lints about world geometry: rooms, gateways and object placement.

use super::declare_lint;

declare_lint! {
    /// ## What it does
    /// Reports two rooms whose rectangles overlap (sharing an edge is fine), and rooms or
    /// boxes that reach outside the arena.
    ///
    /// ## Why is this bad?
    /// A point of the floor would be in two rooms, so the ground-truth room of a robot and
    /// the walls between the rooms are undefined.
    ///
    /// ## Example
    /// ```text
    /// room R1 at (0 m, 0 m) size 5 m x 5 m
    /// room R2 at (4 m, 0 m) size 5 m x 5 m     # overlaps R1 by 1 m
    /// ```
    pub OVERLAPPING_ROOMS, "overlapping-rooms", Error
}

declare_lint! {
    /// ## What it does
    /// Reports a gateway between rooms that share no wall, or whose shared wall is shorter
    /// than the gateway is wide.
    ///
    /// ## Why is this bad?
    /// A gateway is a gap cut into the wall two rooms share; without one there is nothing to
    /// cut.
    ///
    /// ## Example
    /// ```text
    /// gateway R1 - R3 width 1 m     # R1 and R3 touch only at a corner
    /// ```
    pub GATEWAY_NOT_ADJACENT, "gateway-not-adjacent", Error
}

declare_lint! {
    /// ## What it does
    /// Reports an object, landmark region, target or start region outside the arena (error),
    /// or an object placed at a fixed position that lies in no room (warning).
    ///
    /// ## Why is this bad?
    /// An object outside the arena can never be seen; one outside every room has no room to
    /// be evidence for.
    ///
    /// ## Example
    /// ```text
    /// arena 10 m x 10 m
    /// O9 at (12 m, 3 m)
    /// ```
    pub OBJECT_OUTSIDE_ROOM, "object-outside-room", Error
}

declare_lint! {
    /// ## What it does
    /// Estimates by area whether the objects asked for fit into their room or region: each
    /// object needs a square of side 2 (radius + clearance), inside the region shrunk by the
    /// wall thickness and the clearance.
    ///
    /// ## Why is this bad?
    /// Random placement would fail at run time (the simulator reports the exact failure);
    /// this catches the obvious cases before an experiment starts.
    ///
    /// ## Example
    /// ```text
    /// room R1 at (0 m, 0 m) size 1 m x 1 m
    /// R1: 40 O1
    /// ```
    pub OVERCROWDED, "overcrowded", Warning
}
