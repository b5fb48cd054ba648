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

declare_lint! {
    /// ## What it does
    /// Reports an arena wider or taller than `ARENA_SIDE_LIMIT` (1000 m; see
    /// `check::world::ARENA_SIDE_LIMIT`), whether written with `arena` or implied by the rooms.
    ///
    /// ## Why is this bad?
    /// The simulator bins walls, cylinders and paint in grids of 0.5 m cells over the whole
    /// arena: a 10 km arena would take gigabytes per trial before the first tick. The limit
    /// keeps every grid under 4 million cells.
    ///
    /// ## Example
    /// ```text
    /// arena 10000 m x 10000 m
    /// ```
    pub ARENA_TOO_LARGE, "arena-too-large", Error
}

declare_lint! {
    /// ## What it does
    /// Reports a target the simulator could never place: a `target in R` whose disk (with the
    /// 0.1 m it keeps from every wall) is wider than the floor of R inside its walls, or is
    /// covered by boxes; a `target at (x, y)` whose disk lies in no room, or under a box.
    ///
    /// ## Why is this bad?
    /// Every trial would fail at set-up ("could not place the target"), or the target would
    /// be in no room, so no room is the target room.
    ///
    /// ## Example
    /// ```text
    /// room R3 at (5 m, 0 m) size 0.5 m x 5 m
    /// target in R3 radius 0.3 m          # needs 0.8 m of floor each way
    /// ```
    pub TARGET_DOES_NOT_FIT, "target-does-not-fit", Error
}

declare_lint! {
    /// ## What it does
    /// Reports a start region where the simulator can place no robot: smaller than an e-puck,
    /// or covered by a box or walls (a robot's centre keeps its radius plus 0.01 m from every
    /// wall and box, the simulator's rule).
    ///
    /// ## Why is this bad?
    /// Every trial would fail at set-up ("could not place robots in the start region").
    ///
    /// ## Example
    /// ```text
    /// start in R1
    /// box at (0 m, 5 m) size 5 m x 5 m    # fills R1
    /// ```
    pub START_BLOCKED, "start-blocked", Error
}

declare_lint! {
    /// ## What it does
    /// Reports a target room that no chain of passable gateways connects to the start room.
    /// A gateway counts when its rooms share a wall long enough for it, no box closes it, and
    /// an e-puck fits through it.
    ///
    /// ## Why is this bad?
    /// No robot can ever reach the target: every trial runs to the time cap.
    ///
    /// ## Example
    /// ```text
    /// gateway R1 - R2
    /// start in R1
    /// target in R3                       # no gateway leads to R3
    /// ```
    pub UNREACHABLE_TARGET, "unreachable-target", Error
}

declare_lint! {
    /// ## What it does
    /// Reports a gateway no e-puck can pass: narrower than an e-puck (0.07 m), or closed by a
    /// box standing in its gap (at the box).
    ///
    /// ## Why is this bad?
    /// The gateway's floor is painted and its rooms look connected, but robots cannot cross
    /// it; if it was the only way to the target, `unreachable-target` reports that too.
    ///
    /// ## Example
    /// ```text
    /// gateway R1 - R2 width 1 m
    /// box at (4.5 m, 6.5 m) size 1 m x 2 m   # stands in the gap between R1 and R2
    /// ```
    pub GATEWAY_BLOCKED, "gateway-blocked", Warning
}

declare_lint! {
    /// ## What it does
    /// Reports a gateway between two rooms that are already joined by an earlier gateway
    /// (in either order: `R1 - R2` and `R2 - R1` are the same gateway).
    ///
    /// ## Why is this bad?
    /// Both cut the same gap in the same wall, centred on it: the second changes nothing (or
    /// only widens the gap, if its width differs), which is rarely what was meant.
    ///
    /// ## Example
    /// ```text
    /// gateway R1 - R2, R2 - R3, R2 - R1
    /// ```
    pub DUPLICATE_GATEWAY, "duplicate-gateway", Warning
}
