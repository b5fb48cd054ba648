//! Lints about files and names: syntax errors, imports, resolution, arguments, overrides.

use super::declare_lint;

declare_lint! {
    /// ## What it does
    /// Reports a file the parser could not read.
    ///
    /// ## Why is this bad?
    /// Nothing in a file with a syntax error can be checked or run.
    ///
    /// ## Example
    /// ```text
    /// graph g {
    ///     a -> : 0.5      # expected a concept name
    /// }
    /// ```
    pub SYNTAX_ERROR, "syntax-error", Error
}

declare_lint! {
    /// ## What it does
    /// Reports an `import` whose file cannot be read.
    ///
    /// ## Why is this bad?
    /// The names the file should provide are missing, so every use of them fails too.
    ///
    /// ## Example
    /// ```text
    /// import "behavours.fcm"    # the file is behaviours.fcm
    /// ```
    /// Import paths are relative to the importing file.
    pub IMPORT_NOT_FOUND, "import-not-found", Error
}

declare_lint! {
    /// ## What it does
    /// Reports a source file that is not UTF-8 text, at its first bad byte (file, line,
    /// column and byte offset).
    ///
    /// ## Why is this bad?
    /// fcmsim sources are UTF-8; a file saved in another encoding (Latin-1, UTF-16) or a
    /// binary file given by mistake cannot be read at all.
    ///
    /// ## Example
    /// ```text
    /// # r\xe9sum\xe9 written in Latin-1: byte 0xe9 is not UTF-8
    /// ```
    /// Save the file as UTF-8.
    pub NOT_UTF8, "not-utf8", Error
}

declare_lint! {
    /// ## What it does
    /// Reports a file, a name or a number beyond fcmsim's documented limits
    /// (`grammar/README.md`, "Limits"): a source file over 4 MiB, a name over 128
    /// characters, a number whose magnitude does not fit a 32-bit float (the simulator's
    /// numbers; `1e39` would be infinite).
    ///
    /// ## Why is this bad?
    /// Past these limits fcmsim would compute with infinities, or spend memory and time on
    /// input that is certainly a mistake.
    ///
    /// ## Example
    /// ```text
    /// const big = 1e39      # larger than 3.4e38, the largest 32-bit float
    /// ```
    pub LIMIT_EXCEEDED, "limit-exceeded", Error
}

declare_lint! {
    /// ## What it does
    /// Reports files that import each other, directly or through other files.
    ///
    /// ## Why is this bad?
    /// A cycle has no order in which its files could be read; it is always a mistake, since
    /// names are visible along imports in one direction.
    ///
    /// ## Example
    /// ```text
    /// # a.fcm
    /// import "b.fcm"
    /// # b.fcm
    /// import "a.fcm"
    /// ```
    pub IMPORT_CYCLE, "import-cycle", Error
}

declare_lint! {
    /// ## What it does
    /// Reports an `import` none of whose names (nor those of the files it imports) is used by
    /// the importing file.
    ///
    /// ## Why is this bad?
    /// It slows loading, and suggests a dependency that does not exist.
    ///
    /// ## Example
    /// ```text
    /// import "behaviours.fcm"   # no template of behaviours.fcm is used below
    /// graph g { ... }
    /// ```
    pub UNUSED_IMPORT, "unused-import", Warning
}

declare_lint! {
    /// ## What it does
    /// Reports a name that refers to nothing in scope: a concept, constant, template,
    /// parameter, behaviour, room, object, world, device or phase. When a close spelling
    /// exists it is suggested.
    ///
    /// ## Why is this bad?
    /// The model cannot be built without knowing what the name means.
    ///
    /// ## Example
    /// ```text
    /// sensor ps0 = proximity(0)
    /// concept left_front = max(ps0, ps01)    # did you mean `ps0`?
    /// ```
    pub UNKNOWN_NAME, "unknown-name", Error
}

declare_lint! {
    /// ## What it does
    /// Reports a name defined twice in the same scope: two concepts of a graph, two
    /// parameters of a template, two rooms of a world, or two top-level items of one kind.
    ///
    /// ## Why is this bad?
    /// Every use of the name would be ambiguous.
    ///
    /// ## Example
    /// ```text
    /// sensor ps0 = proximity(0)
    /// sensor ps0 = proximity(1)
    /// ```
    pub DUPLICATE_DEFINITION, "duplicate-definition", Error
}

declare_lint! {
    /// ## What it does
    /// Reports a name used as something it is not: an edge into a sensor, an edge out of an
    /// actuator, a stream (`camera`) used as a number, a concept where a behaviour is
    /// expected, a knowledge input of the wrong device, `-> radio` on something other than a
    /// `broadcast` actuator.
    ///
    /// ## Why is this bad?
    /// Sensors are set by the robot and actuators are read by it; the map cannot change
    /// the former or read the latter.
    ///
    /// ## Example
    /// ```text
    /// actuator left_wheel = wheel(left)
    /// sensor   ps0 = proximity(0)
    /// left_wheel -> ps0 : 0.5
    /// ```
    pub WRONG_KIND, "wrong-kind", Error
}

declare_lint! {
    /// ## What it does
    /// Reports a value outside what it may be: a proximity index beyond 0..7, a ground index
    /// beyond 0..2, a non-positive duration, radius, width or size, an empty range, a
    /// gateway wider than the wall it is cut into.
    ///
    /// ## Why is this bad?
    /// The robot or the world described cannot exist.
    ///
    /// ## Example
    /// ```text
    /// sensor ps8 = proximity(8)     # the e-puck has ps0..ps7
    /// ```
    pub BAD_VALUE, "bad-value", Error
}

declare_lint! {
    /// ## What it does
    /// Reports a template parameter without a default that a `use` does not give.
    ///
    /// ## Why is this bad?
    /// The instance's edges would have no weight.
    ///
    /// ## Example
    /// ```text
    /// behaviour walk(speed) { ... }
    /// use walk as w                 # speed is missing
    /// ```
    pub MISSING_ARGUMENT, "missing-argument", Error
}

declare_lint! {
    /// ## What it does
    /// Reports an override (from an experiment sweep or `--set`) whose path names no
    /// constant or instance parameter of the model, or whose unit does not match.
    ///
    /// ## Why is this bad?
    /// The sweep would silently run the unchanged model.
    ///
    /// ## Example
    /// ```text
    /// avoid.weight = -0.3     # the parameter of obstacle_avoidance is `w`
    /// ```
    pub UNKNOWN_OVERRIDE, "unknown-override", Error
}
