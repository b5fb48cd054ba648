//! Uniform grids: static geometry binned once per world, robots re-binned every tick.
//!
//! NOTE: static items are binned (cells of [`CELL`] m) into every cell whose rectangle, grown
//! by a query margin, overlaps the item, so one cell lookup by a robot's centre yields every
//! wall and cylinder within that margin; no deduplication is needed. Robots are
//! counting-sorted into cells at least as large as the range of the neighbour pass (the
//! simulator picks the size: the static grid's cells when they are large enough, see
//! `Sim::new`), so a neighbour query reads the 3 x 3 cells around a robot, which covers every
//! robot within one cell size; after the first tick a robot that changes cell is moved in
//! place (see [`RobotGrid::rebuild`]).

use crate::math::{Real, Vec2};
use crate::sim::world_spec::Rect;

/// Cell size of the static grid and smallest robot-grid cell, m: the largest sensing range
/// of the default e-puck (camera and range-and-bearing, 0.5 m).
pub const CELL: Real = 0.5;

/// Shape of a grid over the arena; positions outside are clamped to the border cells.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridDims {
    pub origin: Vec2,
    pub cell: Real,
    pub nx: u32,
    pub ny: u32,
}

impl GridDims {
    /// A grid covering `[origin, origin + size]` with cells of `cell` m.
    pub fn new(origin: Vec2, size: Vec2, cell: Real) -> GridDims {
        let nx = ((size.x / cell).ceil() as u32).clamp(1, 1 << 14);
        let ny = ((size.y / cell).ceil() as u32).clamp(1, 1 << 14);
        GridDims {
            origin,
            cell,
            nx,
            ny,
        }
    }
    /// Number of cells.
    pub fn len(&self) -> usize {
        self.nx as usize * self.ny as usize
    }
    /// Whether the grid has no cells (never: at least 1 x 1).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Column and row of `p`, clamped into the grid (a NaN coordinate to 0, so a broken
    /// position cannot index out of bounds).
    ///
    /// NOTE: the quotient is clamped to `0..=n - 1` as a float and then truncated, which is
    /// truncating and then clamping (`n - 1` is a whole number, exact in `f32`), with one
    /// comparison each way and a plain conversion rather than `as`'s saturating one (a
    /// test compares the two on every kind of value).
    #[inline]
    pub fn coords(&self, p: Vec2) -> (u32, u32) {
        let q = (p - self.origin) / self.cell;
        // (A grid is at most 2^14 cells wide, `GridDims::new`; the cap keeps the conversion
        // below sound for any fields.)
        let hi = |n: u32| (n - 1).min(1 << 24) as Real;
        let hi = Vec2::new(hi(self.nx), hi(self.ny));
        (cell_coord(q.x, hi.x), cell_coord(q.y, hi.y))
    }
    /// Cell index of `p`.
    #[inline]
    pub fn index(&self, p: Vec2) -> usize {
        let (cx, cy) = self.coords(p);
        cy as usize * self.nx as usize + cx as usize
    }
    /// Inclusive cell ranges overlapping the rectangle `[min, max]`.
    fn range(&self, min: Vec2, max: Vec2) -> (u32, u32, u32, u32) {
        let (x0, y0) = self.coords(min);
        let (x1, y1) = self.coords(max);
        (x0, y0, x1, y1)
    }
}

/// `q` clamped to `0..=hi` (NaN to 0) and truncated: `(q.max(0.0) as u32).min(hi as u32)`
/// for a whole `hi` of at most 2^24.
#[inline(always)]
fn cell_coord(q: Real, hi: Real) -> u32 {
    let q = if q > 0.0 { q } else { 0.0 };
    let q = if q < hi { q } else { hi };
    // SAFETY: `q` is a number in `0..=hi` (not NaN), and `hi <= 2^24` fits an `i32`: the
    // only caller, `GridDims::coords`, passes `(n - 1).min(2^24)` as a float, a whole number
    // in `0..=2^24` (checked here in debug builds).
    debug_assert!((0.0..=16_777_216.0).contains(&hi));
    unsafe { q.to_int_unchecked::<i32>() as u32 }
}

/// Compressed lists of item indices per cell.
#[derive(Clone, Debug, Default)]
pub struct CellLists {
    pub offsets: Vec<u32>,
    pub items: Vec<u32>,
}

impl CellLists {
    /// Bins item `i` (bounds `bounds[i]`, grown by `margin`) into every overlapping cell.
    pub fn build(dims: &GridDims, bounds: &[Rect], margin: Real) -> CellLists {
        let mut counts = vec![0u32; dims.len() + 1];
        let grown = |r: &Rect| (r.min - Vec2::splat(margin), r.max + Vec2::splat(margin));
        for r in bounds {
            let (lo, hi) = grown(r);
            let (x0, y0, x1, y1) = dims.range(lo, hi);
            for cy in y0..=y1 {
                for cx in x0..=x1 {
                    counts[cy as usize * dims.nx as usize + cx as usize + 1] += 1;
                }
            }
        }
        for i in 1..counts.len() {
            counts[i] += counts[i - 1];
        }
        let mut items = vec![0u32; counts[dims.len()] as usize];
        let mut fill = counts.clone();
        for (i, r) in bounds.iter().enumerate() {
            let (lo, hi) = grown(r);
            let (x0, y0, x1, y1) = dims.range(lo, hi);
            for cy in y0..=y1 {
                for cx in x0..=x1 {
                    let c = cy as usize * dims.nx as usize + cx as usize;
                    items[fill[c] as usize] = i as u32;
                    fill[c] += 1;
                }
            }
        }
        CellLists {
            offsets: counts,
            items,
        }
    }
    /// Items binned in cell `c`, in ascending index order.
    #[inline]
    pub fn get(&self, c: usize) -> &[u32] {
        &self.items[self.offsets[c] as usize..self.offsets[c + 1] as usize]
    }
    /// Heap bytes held.
    pub fn heap_bytes(&self) -> usize {
        (self.offsets.capacity() + self.items.capacity()) * 4
    }
    /// The lists as two slices, to look cells up in a loop (see [`CellView`]).
    #[inline]
    pub fn view(&self) -> CellView<'_> {
        CellView {
            offsets: &self.offsets,
            items: &self.items,
        }
    }
}

/// [`CellLists`] borrowed as slices: [`CellView::get`] is [`CellLists::get`].
///
/// NOTE: a loop over robots that takes the view once holds the slices' addresses and lengths
/// as values, rather than loading them from the lists at every lookup (the loop's calls and
/// stores keep the compiler from hoisting those loads itself).
#[derive(Clone, Copy, Debug)]
pub struct CellView<'a> {
    offsets: &'a [u32],
    items: &'a [u32],
}

impl<'a> CellView<'a> {
    /// Items binned in cell `c`, in ascending index order.
    #[inline]
    pub fn get(self, c: usize) -> &'a [u32] {
        &self.items[self.offsets[c] as usize..self.offsets[c + 1] as usize]
    }
}

/// Three [`CellLists`] of one grid side by side: per cell, its items of the first, second and
/// third lists, one after the other in one array, so that one lookup yields all three.
///
/// NOTE: the sense pass looks up walls, cylinders and paint for every robot; three
/// [`CellView::get`]s cost three pairs of offset loads and their range checks, this one.
#[derive(Clone, Debug, Default)]
pub struct CellTriples {
    /// Per cell, where its first, second and third lists start and where the third ends.
    offsets: Vec<[u32; 4]>,
    items: Vec<u32>,
}

impl CellTriples {
    /// The lists of `a`, `b` and `c` (built over the same grid) merged cell by cell.
    pub fn merge(a: &CellLists, b: &CellLists, c: &CellLists) -> CellTriples {
        let cells = a.offsets.len().saturating_sub(1);
        debug_assert!(b.offsets.len() == cells + 1 && c.offsets.len() == cells + 1);
        let mut items = Vec::with_capacity(a.items.len() + b.items.len() + c.items.len());
        let mut offsets = Vec::with_capacity(cells);
        for cell in 0..cells {
            let mut o = [0; 4];
            for (k, lists) in [a, b, c].into_iter().enumerate() {
                o[k] = items.len() as u32;
                items.extend_from_slice(lists.get(cell));
            }
            o[3] = items.len() as u32;
            offsets.push(o);
        }
        // (So that no offset above was truncated: `TriplesView::get` relies on them.)
        assert!(u32::try_from(items.len()).is_ok(), "fewer than 2^32 items");
        CellTriples { offsets, items }
    }
    /// Heap bytes held.
    pub fn heap_bytes(&self) -> usize {
        self.offsets.capacity() * 16 + self.items.capacity() * 4
    }
    /// The lists as two slices, to look cells up in a loop (see [`CellView`]).
    #[inline]
    pub fn view(&self) -> TriplesView<'_> {
        TriplesView {
            offsets: &self.offsets,
            items: &self.items,
        }
    }
}

/// [`CellTriples`] borrowed as slices (see [`CellView`]).
#[derive(Clone, Copy, Debug)]
pub struct TriplesView<'a> {
    offsets: &'a [[u32; 4]],
    items: &'a [u32],
}

impl<'a> TriplesView<'a> {
    /// Cell `c`'s three lists: those [`CellLists::get`] gives for it in each of the merged
    /// lists (empty ones for a cell out of the grid).
    #[inline]
    pub fn get(self, c: usize) -> [&'a [u32]; 3] {
        let Some(&[o0, o1, o2, o3]) = self.offsets.get(c) else {
            return [&[]; 3];
        };
        let (o0, o1, o2, o3) = (o0 as usize, o1 as usize, o2 as usize, o3 as usize);
        // SAFETY: `CellTriples::merge`, the only maker of non-empty triples, writes each
        // cell's offsets as the lengths of `items` while it appends them, so `o0 <= o1 <= o2
        // <= o3 <= items.len()`; neither is changed after (private fields, no `&mut` access).
        // (Checked slicing here was a third of the lookup's instructions.)
        unsafe {
            [
                self.items.get_unchecked(o0..o1),
                self.items.get_unchecked(o1..o2),
                self.items.get_unchecked(o2..o3),
            ]
        }
    }
}

/// Two lists per cell of items kept by value (copies, not indices), both read with one
/// lookup ([`PairsView::get`]).
#[derive(Clone, Debug)]
pub struct CellPairs<A, B> {
    /// Per cell: where its `A`s start and end, where its `B`s start and end.
    offsets: Vec<[u32; 4]>,
    a: Vec<A>,
    b: Vec<B>,
}

impl<A, B> Default for CellPairs<A, B> {
    fn default() -> Self {
        CellPairs {
            offsets: Vec::new(),
            a: Vec::new(),
            b: Vec::new(),
        }
    }
}

impl<A, B> CellPairs<A, B> {
    /// The lists of cells `0..cells`: `fill(c, a, b)` pushes cell `c`'s items.
    pub fn build(cells: usize, mut fill: impl FnMut(usize, &mut Vec<A>, &mut Vec<B>)) -> Self {
        let mut out = CellPairs {
            offsets: Vec::with_capacity(cells),
            a: Vec::new(),
            b: Vec::new(),
        };
        for c in 0..cells {
            let (a0, b0) = (out.a.len(), out.b.len());
            fill(c, &mut out.a, &mut out.b);
            let len = |l: usize| u32::try_from(l).expect("fewer than 2^32 items");
            out.offsets
                .push([len(a0), len(out.a.len()), len(b0), len(out.b.len())]);
        }
        // (`fill` has the vectors: one that removed items would leave earlier cells'
        // offsets past their ends, which `PairsView::get` relies on.)
        let (na, nb) = (out.a.len(), out.b.len());
        assert!(
            out.offsets.iter().all(|&[a0, a1, b0, b1]| {
                a0 <= a1 && a1 as usize <= na && b0 <= b1 && b1 as usize <= nb
            }),
            "a cell's items were removed while later cells were filled"
        );
        out
    }
    /// Heap bytes held.
    pub fn heap_bytes(&self) -> usize {
        self.offsets.capacity() * 16
            + self.a.capacity() * size_of::<A>()
            + self.b.capacity() * size_of::<B>()
    }
    /// The lists as slices, to look cells up in a loop (see [`CellView`]).
    #[inline]
    pub fn view(&self) -> PairsView<'_, A, B> {
        PairsView {
            offsets: &self.offsets,
            a: &self.a,
            b: &self.b,
        }
    }
}

/// [`CellPairs`] borrowed as slices (see [`CellView`]).
#[derive(Debug)]
pub struct PairsView<'a, A, B> {
    offsets: &'a [[u32; 4]],
    a: &'a [A],
    b: &'a [B],
}

impl<A, B> Clone for PairsView<'_, A, B> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<A, B> Copy for PairsView<'_, A, B> {}

impl<'a, A, B> PairsView<'a, A, B> {
    /// Cell `c`'s two lists (empty ones for a cell out of the grid).
    #[inline]
    pub fn get(self, c: usize) -> (&'a [A], &'a [B]) {
        let Some(&[a0, a1, b0, b1]) = self.offsets.get(c) else {
            return (&[], &[]);
        };
        // SAFETY: `CellPairs::build`, the only maker of offsets, writes each cell's as the
        // lengths of `a` and `b` before and after the cell's items are appended, and asserts
        // `a0 <= a1 <= a.len()` and `b0 <= b1 <= b.len()` for every cell once all are filled
        // (its `fill` could remove items); neither is changed after (private fields, no
        // `&mut` access).
        unsafe {
            (
                self.a.get_unchecked(a0 as usize..a1 as usize),
                self.b.get_unchecked(b0 as usize..b1 as usize),
            )
        }
    }
}

/// Robots sorted by cell, rebuilt every tick into the same buffers.
///
/// NOTE: the cells of `dims` with a ring of empty cells around them: `start` and `cell_of`
/// index the padded grid, `nx + 2` cells wide, where `dims`' cell `(x, y)` is `(x + 1, y + 1)`.
/// The 3 x 3 block around any cell is then inside the padded grid, so a neighbour query reads
/// three fixed ranges of `order`, without clamping the block to the grid's edges.
#[derive(Clone, Debug)]
pub struct RobotGrid {
    pub dims: GridDims,
    /// `start[c]..start[c + 1]` indexes `order` for padded cell `c`.
    pub start: Vec<u32>,
    /// Robot indices sorted by cell, ascending robot index inside a cell.
    pub order: Vec<u32>,
    cell_of: Vec<u32>,
    /// Column and row of each robot's cell at the last rebuild.
    coords_of: Vec<(u32, u32)>,
    /// Whether `start` and `order` hold the binning of `cell_of` (false until the first
    /// rebuild).
    built: bool,
    /// The robot pairs of the last [`RobotGrid::find_links`], both ways, in [`Link`] order.
    links: Vec<Link>,
    /// [`RobotGrid::rebuild`]'s working copy of the robots' new cells.
    next_cell: Vec<u32>,
}

/// Records the pair `i`, `j` both ways ([`RobotGrid::find_links`]; out of the loop, which
/// seldom finds one, so that the loop keeps its registers).
#[cold]
#[inline(never)]
fn link(links: &mut Vec<Link>, cell_of: &[u32], i: u32, j: u32) {
    let cell = |r: u32| cell_of.get(r as usize).copied().unwrap_or(0);
    links.push(Link {
        r: i,
        cell: cell(j),
        j,
    });
    links.push(Link {
        r: j,
        cell: cell(i),
        j: i,
    });
}

/// Robot `j` near robot `r` ([`RobotGrid::find_links`]), with `j`'s padded cell.
///
/// NOTE: ordered by `(r, cell, j)`, a robot's links are the robots near it in the order
/// [`NearView::block`]'s rows list them: by padded cell (by row of cells, then by cell), then
/// by robot index.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord)]
pub struct Link {
    pub r: u32,
    pub cell: u32,
    pub j: u32,
}

impl RobotGrid {
    /// An empty grid for `robots` robots.
    pub fn new(dims: GridDims, robots: usize) -> RobotGrid {
        RobotGrid {
            dims,
            start: vec![0; (dims.nx as usize + 2) * (dims.ny as usize + 2) + 1],
            order: vec![0; robots],
            cell_of: vec![0; robots],
            coords_of: vec![(0, 0); robots],
            built: false,
            // (Room for 8 robots near each on average, both ways, so that steps allocate
            // nothing in the swarms of the tests and benchmarks; a denser swarm grows it to
            // its high-water mark, as `Sim`'s contact pairs grow theirs.)
            links: Vec::with_capacity(robots * 16),
            next_cell: vec![0; robots],
        }
    }
    /// Lists every pair of robots within `range2` (squared distance, `pos[j] - pos[i]`'s
    /// squared length, strictly below) of each other, both ways, in [`Link`] order (see
    /// [`NearView::links`]); the robots are those of the last rebuild, at `pos`.
    ///
    /// NOTE: the grid's cells are at least the range, so every such pair lies in one 3 x 3
    /// block. Each pair is visited once: from the robot of the two that comes first in
    /// `order`, robots later in its own cell and in the cell to its right (one run of
    /// `order`, since cells are sorted row by row), and robots in the three cells of the
    /// next row (another run). The visits cost half those of every robot reading its whole
    /// block, and a pair's squared distance is the same bits both ways (`a - b` is `-(b -
    /// a)` exactly, and the squares are equal).
    pub fn find_links(&mut self, pos: &[Vec2], range2: Real) {
        let RobotGrid {
            dims,
            start,
            order,
            cell_of,
            links,
            ..
        } = self;
        links.clear();
        let width = dims.nx as usize + 2;
        // (Slices, so that the loop holds their addresses rather than reloading them past
        // the calls that record a pair.)
        let (start, order, cell_of) = (&start[..], &order[..], &cell_of[..]);
        for (k, &i) in order.iter().enumerate() {
            let i = i as usize;
            let c = cell_of[i] as usize;
            // Later robots of its cell and the cell to its right; the next row's three cells.
            let Some(s) = start.get(c + 2..c + width + 3) else {
                continue;
            };
            let (right, below, below_end) =
                (s[0] as usize, s[width - 3] as usize, s[width] as usize);
            // (Most robots have no robot after them in their cell, the cell to its right or
            // the next row's three cells: one test.)
            if right == k + 1 && below == below_end {
                continue;
            }
            let p = pos[i];
            // (Robot `i` is in slot `k` of cell `c`, so `k < right`; cell starts ascend.)
            let runs = [&order[k + 1..right], &order[below..below_end]];
            for run in runs {
                for &j in run {
                    if (pos[j as usize] - p).length_squared() < range2 {
                        link(links, cell_of, i as u32, j);
                    }
                }
            }
        }
        if links.len() > 2 {
            links.sort_unstable();
        } else if links.len() == 2 && links[1] < links[0] {
            links.swap(0, 1);
        }
    }
    /// Re-bins every robot (allocation-free).
    ///
    /// NOTE: the binning is a function of the robots' cells alone (each cell's robots in
    /// ascending order), and a robot moves a centimetre or so per tick in cells of half a
    /// metre or more, so on most ticks few robots change cell. Each one that does is moved
    /// in place (its slot shifted to the new cell, the cell starts in between adjusted);
    /// when that work would exceed a full counting sort (the first build, many robots
    /// placed anew) the grid is rebuilt from scratch. Both give the same `start` and
    /// `order`.
    pub fn rebuild(&mut self, pos: &[Vec2]) {
        let mut budget = if self.built { self.start.len() } else { 0 };
        let dims = self.dims;
        let n = pos.len().min(self.coords_of.len());
        // Every robot's cell, in a pass of its own (it vectorises), then the robots whose
        // cell changed.
        bin_robots(
            dims,
            &pos[..n],
            &mut self.coords_of[..n],
            &mut self.next_cell[..n],
        );
        // (Eight robots at a time, compared as arrays, since most groups have none that
        // changed cell; the robots of a group that has are visited in order.)
        let (cell_of, next) = (&mut self.cell_of[..n], &self.next_cell[..n]);
        let (start, order) = (&mut self.start[..], &mut self.order[..]);
        let (groups, _) = next.as_chunks::<8>();
        for (g, new) in groups.iter().enumerate() {
            let old = &cell_of[g * 8..][..8];
            if old == new {
                continue;
            }
            for r in g * 8..g * 8 + 8 {
                move_robot(r, cell_of, next, start, order, &mut budget);
            }
        }
        for r in groups.len() * 8..n {
            move_robot(r, cell_of, next, start, order, &mut budget);
        }
        if budget > 0 {
            return;
        }
        self.full_rebuild();
    }
    /// Counting sort of `cell_of` into `start` and `order`.
    fn full_rebuild(&mut self) {
        self.built = true;
        self.start.fill(0);
        for &c in &self.cell_of {
            self.start[c as usize + 1] += 1;
        }
        for i in 1..self.start.len() {
            self.start[i] += self.start[i - 1];
        }
        // Fill from the back so that each cell ends up in ascending robot order while
        // `start[c]` is restored to the beginning of cell `c`.
        for r in (0..self.cell_of.len()).rev() {
            let c = self.cell_of[r] as usize + 1;
            self.start[c] -= 1;
            self.order[self.start[c] as usize] = r as u32;
        }
        // After the backward fill, start[c + 1] holds the beginning of cell c; shift down.
        self.start.copy_within(1.., 0);
        let n = self.start.len();
        self.start[n - 1] = self.cell_of.len() as u32;
    }
    /// Calls `f(j)` for every robot in the 3 x 3 cells around `p`, by row, then by cell, then
    /// by robot index.
    #[inline]
    pub fn for_near(&self, p: Vec2, f: impl FnMut(usize)) {
        self.for_near_cell(self.dims.coords(p), f);
    }
    /// Calls `f(j)` for every robot in the 3 x 3 cells around robot `r`'s cell at the last
    /// rebuild (robot `r` included): [`RobotGrid::for_near`] of its position then, without
    /// computing the cell again.
    #[inline]
    pub fn for_near_robot(&self, r: usize, f: impl FnMut(usize)) {
        self.for_near_cell(self.coords_of[r], f);
    }
    /// Robot `r`'s cell at the last rebuild, as an index of `dims` (row-major).
    #[inline]
    pub fn cell(&self, r: usize) -> usize {
        let (cx, cy) = self.coords_of[r];
        cy as usize * self.dims.nx as usize + cx as usize
    }
    #[inline]
    fn for_near_cell(&self, xy: (u32, u32), f: impl FnMut(usize)) {
        self.view().for_near_cell(xy, f);
    }
    /// The grid borrowed as slices, for a loop over robots (see [`NearView`]).
    #[inline]
    pub fn view(&self) -> NearView<'_> {
        NearView {
            start: &self.start,
            order: &self.order,
            coords_of: &self.coords_of,
            links: &self.links,
            nx: self.dims.nx as usize,
        }
    }
    /// Heap bytes held.
    pub fn heap_bytes(&self) -> usize {
        (self.start.capacity()
            + self.order.capacity()
            + self.cell_of.capacity()
            + self.next_cell.capacity())
            * 4
            + self.coords_of.capacity() * 8
            + self.links.capacity() * size_of::<Link>()
    }
}

/// Every robot's column and row in `dims` (`coords_of`) and its padded cell (`next`, see
/// [`RobotGrid`]), at `pos`: [`RobotGrid::rebuild`]'s first pass. Compiled twice, a baseline
/// copy and one with AVX2 (`multiversion`, chosen at run time when the CPU has it).
///
/// NOTE: the copies do the same operations in the same order (a subtraction, a division,
/// the clamps and the truncation of [`GridDims::coords`], then integer arithmetic), each
/// exact in IEEE arithmetic, so they give the same cells; the AVX2 copy does 8 robots a step
/// where the baseline does 4 (the unit test `the_avx2_binning_is_the_baseline_copys`).
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn bin_robots(dims: GridDims, pos: &[Vec2], coords_of: &mut [(u32, u32)], next: &mut [u32]) {
    bin_robots_with(dims, pos, coords_of, next);
}

/// [`bin_robots`]'s body (inlined into each copy).
#[inline(always)]
fn bin_robots_with(dims: GridDims, pos: &[Vec2], coords_of: &mut [(u32, u32)], next: &mut [u32]) {
    let width = dims.nx + 2;
    for ((xy, c), p) in coords_of.iter_mut().zip(next.iter_mut()).zip(pos) {
        let (cx, cy) = dims.coords(*p);
        *xy = (cx, cy);
        *c = (cy + 1) * width + cx + 1;
    }
}

/// Robot `r`'s new cell `next[r]` into `cell_of[r]`; when it changed and `budget` is left,
/// the robot moved in place ([`relocate`]) and its cost taken from `budget` ([`RobotGrid::rebuild`]).
#[inline(always)]
fn move_robot(
    r: usize,
    cell_of: &mut [u32],
    next: &[u32],
    start: &mut [u32],
    order: &mut [u32],
    budget: &mut usize,
) {
    let (old, c) = (cell_of[r], next[r]);
    if old != c {
        cell_of[r] = c;
        if *budget > 0 {
            let cost = relocate(start, order, r as u32, old as usize, c as usize);
            *budget = budget.saturating_sub(cost);
        }
    }
}

/// Moves robot `r` from cell `a` to cell `b` in a consistent grid (`start`, `order` of a
/// [`RobotGrid`]); returns the work done (slots and cell starts touched), or `usize::MAX` when
/// `r` is not in cell `a` (the grid is then left for a full rebuild).
#[inline(never)]
fn relocate(start: &mut [u32], order: &mut [u32], r: u32, a: usize, b: usize) -> usize {
    let (sa, ea) = (start[a] as usize, start[a + 1] as usize);
    let Some(k) = order[sa..ea].iter().position(|&x| x == r) else {
        return usize::MAX;
    };
    let i = sa + k;
    let (sb, eb) = (start[b] as usize, start[b + 1] as usize);
    // First slot of cell b holding a robot above r.
    let ins = sb + order[sb..eb].partition_point(|&x| x < r);
    if a < b {
        order.copy_within(i + 1..ins, i);
        order[ins - 1] = r;
        for s in &mut start[a + 1..=b] {
            *s -= 1;
        }
        (ins - i) + (b - a)
    } else {
        order.copy_within(ins..i, ins + 1);
        order[ins] = r;
        for s in &mut start[b + 1..=a] {
            *s += 1;
        }
        (i - ins) + (a - b)
    }
}

/// A [`RobotGrid`] borrowed as slices: the same queries, for a loop over robots that takes
/// the view once (see [`CellView`]).
#[derive(Clone, Copy, Debug)]
pub struct NearView<'a> {
    start: &'a [u32],
    order: &'a [u32],
    coords_of: &'a [(u32, u32)],
    links: &'a [Link],
    nx: usize,
}

impl<'a> NearView<'a> {
    /// The links of the last [`RobotGrid::find_links`], in [`Link`] order: robot `r`'s are
    /// the run of those with `r` as [`Link::r`], the robots near it in block order.
    #[inline]
    pub fn links(self) -> &'a [Link] {
        self.links
    }
    /// [`RobotGrid::for_near_robot`].
    #[inline]
    pub fn for_near_robot(self, r: usize, f: impl FnMut(usize)) {
        self.for_near_cell(self.coords_of[r], f);
    }
    /// Robot `r`'s cell ([`NearView::cell`]) and the robots of the 3 x 3 cells around it as
    /// three rows of `order`: the robots [`NearView::for_near_robot`] visits, in its order
    /// (`r` included). Out of the grid: cell 0 and no robots.
    #[inline]
    pub fn block(self, r: usize) -> (usize, [&'a [u32]; 3]) {
        let Some(&(cx, cy)) = self.coords_of.get(r) else {
            return (0, [&[]; 3]);
        };
        let cell = cy as usize * self.nx + cx as usize;
        let width = self.nx + 2;
        let first = cy as usize * width + cx as usize;
        let Some(s) = self.start.get(first..first + 2 * width + 4) else {
            return (cell, [&[]; 3]);
        };
        let row = |k: usize| {
            let (a, b) = (s[k] as usize, s[k + 3] as usize);
            self.order.get(a..b).unwrap_or(&[])
        };
        (cell, [row(0), row(width), row(2 * width)])
    }
    /// [`RobotGrid::cell`].
    #[inline]
    pub fn cell(self, r: usize) -> usize {
        let (cx, cy) = self.coords_of[r];
        cy as usize * self.nx + cx as usize
    }
    #[inline]
    fn for_near_cell(self, (cx, cy): (u32, u32), mut f: impl FnMut(usize)) {
        let width = self.nx + 2;
        // The padded cell's top-left neighbour; the block's rows start `width` apart.
        let first = cy as usize * width + cx as usize;
        let Some(s) = self.start.get(first..first + 2 * width + 4) else {
            return;
        };
        for row in [0, width, 2 * width] {
            let (a, b) = (s[row] as usize, s[row + 3] as usize);
            for &j in self.order.get(a..b).unwrap_or(&[]) {
                f(j as usize);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn robot_grid_finds_neighbours_in_order() {
        let dims = GridDims::new(Vec2::ZERO, Vec2::new(3.0, 3.0), CELL);
        let mut g = RobotGrid::new(dims, 4);
        let pos = [
            Vec2::new(0.1, 0.1),
            Vec2::new(2.9, 2.9),
            Vec2::new(0.6, 0.2),
            Vec2::new(0.2, 0.3),
        ];
        g.rebuild(&pos);
        let mut seen = Vec::new();
        g.for_near(Vec2::new(0.1, 0.1), |j| seen.push(j));
        seen.sort();
        assert_eq!(seen, vec![0, 2, 3]);
        let mut far = Vec::new();
        g.for_near(Vec2::new(2.9, 2.9), |j| far.push(j));
        assert_eq!(far, vec![1]);
        // The block of a robot: its cell and the robots `for_near_robot` visits, in order.
        for r in 0..pos.len() {
            let mut visited = Vec::new();
            g.for_near_robot(r, |j| visited.push(j as u32));
            let (cell, rows) = g.view().block(r);
            assert_eq!(cell, g.cell(r));
            assert_eq!(rows.concat(), visited);
        }
        assert_eq!(g.view().block(4), (0, [&[] as &[u32]; 3]));
    }

    #[test]
    fn robot_grid_rebuilds_when_a_robot_changes_cell() {
        let dims = GridDims::new(Vec2::ZERO, Vec2::new(3.0, 3.0), CELL);
        let mut g = RobotGrid::new(dims, 3);
        // Every robot in cell 0 on the first rebuild: the grid must still be built.
        let mut pos = [
            Vec2::new(0.1, 0.1),
            Vec2::new(0.2, 0.1),
            Vec2::new(0.3, 0.1),
        ];
        g.rebuild(&pos);
        let near = |g: &RobotGrid, p: Vec2| {
            let mut v = Vec::new();
            g.for_near(p, |j| v.push(j));
            v
        };
        assert_eq!(near(&g, Vec2::new(0.1, 0.1)), vec![0, 1, 2]);
        // A move inside the cell keeps the binning; a move across cells re-bins.
        pos[1] = Vec2::new(0.25, 0.15);
        g.rebuild(&pos);
        assert_eq!(near(&g, Vec2::new(0.1, 0.1)), vec![0, 1, 2]);
        pos[2] = Vec2::new(2.9, 2.9);
        g.rebuild(&pos);
        assert_eq!(near(&g, Vec2::new(0.1, 0.1)), vec![0, 1]);
        assert_eq!(near(&g, Vec2::new(2.9, 2.9)), vec![2]);
        let fresh = {
            let mut f = RobotGrid::new(dims, 3);
            f.rebuild(&pos);
            (f.start, f.order)
        };
        assert_eq!((g.start.clone(), g.order.clone()), fresh);
    }

    #[test]
    fn robot_grid_moved_in_place_equals_rebuilt() {
        use rand::RngExt;
        let dims = GridDims::new(Vec2::ZERO, Vec2::new(4.0, 3.0), CELL);
        let n = 30;
        let mut rng = crate::rng::derive(5, &[14]);
        let mut pos: Vec<Vec2> = (0..n)
            .map(|_| Vec2::new(rng.random::<Real>() * 4.0, rng.random::<Real>() * 3.0))
            .collect();
        let mut g = RobotGrid::new(dims, n);
        g.rebuild(&pos);
        for step in 0..400 {
            // Small steps (a few robots change cell), now and then a jump or many jumps.
            let jumps = if step % 50 == 49 { n } else { 1 };
            for (r, p) in pos.iter_mut().enumerate() {
                let big = r < jumps && rng.random_bool(0.5);
                let s = if big { 3.0 } else { 0.08 };
                let d = Vec2::new(rng.random::<Real>() - 0.5, rng.random::<Real>() - 0.5) * s;
                *p = (*p + d).clamp(Vec2::splat(-0.2), Vec2::new(4.2, 3.2));
            }
            g.rebuild(&pos);
            let mut fresh = RobotGrid::new(dims, n);
            fresh.rebuild(&pos);
            assert_eq!(g.start, fresh.start, "step {step}");
            assert_eq!(g.order, fresh.order, "step {step}");
            // Both are the binning of every robot's padded cell, computed here on its own.
            let width = dims.nx + 2;
            let cell = |p: Vec2| {
                let (cx, cy) = dims.coords(p);
                ((cy + 1) * width + cx + 1) as usize
            };
            let mut want: Vec<u32> = (0..n as u32).collect();
            want.sort_by_key(|&r| (cell(pos[r as usize]), r));
            assert_eq!(g.order, want, "step {step}");
            for (c, w) in g.start.windows(2).enumerate() {
                let count = pos.iter().filter(|&&p| cell(p) == c).count();
                assert_eq!((w[1] - w[0]) as usize, count, "step {step} cell {c}");
            }
        }
    }

    #[test]
    fn coords_are_the_saturating_casts() {
        // The clamp-then-truncate of `coords` against `as`'s saturation then `min`, on
        // ordinary, boundary, negative, huge, infinite and NaN positions.
        let dims = GridDims::new(Vec2::new(-1.0, 0.5), Vec2::new(10.0, 7.3), CELL);
        let old = |p: Vec2| {
            let q = (p - dims.origin) / dims.cell;
            let cx = (q.x.max(0.0) as u32).min(dims.nx - 1);
            let cy = (q.y.max(0.0) as u32).min(dims.ny - 1);
            (cx, cy)
        };
        let mut rng = crate::rng::derive(5, &[16]);
        use rand::RngExt;
        let special = [
            0.0,
            -0.0,
            -1.0,
            0.5,
            4.0,
            7.8,
            9.0,
            1e30,
            -1e30,
            Real::INFINITY,
            Real::NEG_INFINITY,
            Real::NAN,
            Real::MIN_POSITIVE,
        ];
        for &x in &special {
            for &y in &special {
                let p = Vec2::new(x, y);
                assert_eq!(dims.coords(p), old(p), "{p}");
            }
        }
        for _ in 0..100_000 {
            let p = Vec2::new(
                rng.random::<Real>() * 14.0 - 2.5,
                rng.random::<Real>() * 10.0 - 1.0,
            );
            assert_eq!(dims.coords(p), old(p), "{p}");
            // Cell edges exactly.
            let e = Vec2::new((p.x * 2.0).round() / 2.0, (p.y * 2.0).round() / 2.0);
            assert_eq!(dims.coords(e), old(e), "{e}");
        }
    }

    #[test]
    fn the_avx2_binning_is_the_baseline_copys() {
        // `bin_robots` as dispatched (the AVX2 copy on a CPU with AVX2) against its body
        // compiled without AVX2, on positions inside and outside the grid, on cell edges,
        // and not finite; every length from 0 to 40 (the vector loops' remainders).
        use rand::RngExt;
        #[inline(never)]
        fn baseline(d: GridDims, p: &[Vec2], xy: &mut [(u32, u32)], c: &mut [u32]) {
            bin_robots_with(d, p, xy, c);
        }
        let dims = GridDims::new(Vec2::new(-0.3, 0.2), Vec2::new(4.0, 3.0), CELL);
        let mut rng = crate::rng::derive(5, &[18]);
        let odd = [
            Real::NAN,
            Real::INFINITY,
            Real::NEG_INFINITY,
            -0.0,
            1e30,
            -1e30,
        ];
        for k in 0..2000 {
            let n = k % 41;
            let pos: Vec<Vec2> = (0..n)
                .map(|i| match (k + i) % 9 {
                    0 => Vec2::new(odd[i % 6], rng.random::<Real>() * 3.0),
                    1 => Vec2::new((rng.random::<Real>() * 10.0).round() * 0.5 - 0.3, 0.7),
                    _ => Vec2::new(
                        rng.random::<Real>() * 5.0 - 0.5,
                        rng.random::<Real>() * 4.0 - 0.5,
                    ),
                })
                .collect();
            let (mut xy_a, mut c_a) = (vec![(0, 0); n], vec![0; n]);
            let (mut xy_b, mut c_b) = (vec![(7, 7); n], vec![7; n]);
            bin_robots(dims, &pos, &mut xy_a, &mut c_a);
            baseline(dims, &pos, &mut xy_b, &mut c_b);
            assert_eq!((&xy_a, &c_a), (&xy_b, &c_b), "{pos:?}");
            for (p, &xy) in pos.iter().zip(&xy_a) {
                assert_eq!(xy, dims.coords(*p));
            }
        }
    }

    #[test]
    fn links_are_the_blocks_robots_in_range() {
        // Every robot's run of links is what its 3 x 3 block gives within range, in the
        // block's order; with robots moved in place and rebuilt, crowded and spread.
        use rand::RngExt;
        let dims = GridDims::new(Vec2::ZERO, Vec2::new(4.0, 3.0), CELL);
        let n = 60;
        let mut rng = crate::rng::derive(5, &[17]);
        let mut pos: Vec<Vec2> = (0..n)
            .map(|_| Vec2::new(rng.random::<Real>() * 4.0, rng.random::<Real>() * 3.0))
            .collect();
        let mut g = RobotGrid::new(dims, n);
        let mut found = 0;
        for step in 0..300 {
            for p in pos.iter_mut() {
                let s = if step % 60 == 59 { 3.0 } else { 0.1 };
                let d = Vec2::new(rng.random::<Real>() - 0.5, rng.random::<Real>() - 0.5) * s;
                *p = (*p + d).clamp(Vec2::splat(-0.2), Vec2::new(4.2, 3.2));
            }
            if step % 7 == 0 {
                pos[step % n] = pos[(step + 1) % n];
            }
            g.rebuild(&pos);
            let range2 = [0.01, 0.09, 0.25][step % 3];
            g.find_links(&pos, range2);
            let view = g.view();
            let links = view.links();
            let mut next = 0;
            for r in 0..n {
                let mut want = Vec::new();
                let (_, rows) = view.block(r);
                for &j in rows.concat().iter() {
                    if j as usize != r && (pos[j as usize] - pos[r]).length_squared() < range2 {
                        want.push(j);
                    }
                }
                let mut got = Vec::new();
                while next < links.len() && links[next].r as usize == r {
                    got.push(links[next].j);
                    next += 1;
                }
                assert_eq!(got, want, "step {step} robot {r}");
                found += got.len();
            }
            assert_eq!(next, links.len());
        }
        assert!(found > 1000, "{found}");
    }

    #[test]
    fn cell_pairs_refuse_a_fill_that_removes_items() {
        // A `fill` that empties the lists after earlier cells were filled would leave their
        // offsets past the ends: `build` panics rather than hand them to `PairsView::get`.
        let ok = CellPairs::<u8, u16>::build(3, |c, a, b| {
            a.push(c as u8);
            b.extend([1, 2].map(|x| x + c as u16));
        });
        assert_eq!(ok.view().get(2), (&[2u8][..], &[3u16, 4][..]));
        assert_eq!(ok.view().get(3), (&[][..], &[][..]));
        let bad = std::panic::catch_unwind(|| {
            CellPairs::<u8, u16>::build(3, |c, a, b| {
                if c == 2 {
                    a.clear();
                }
                a.push(c as u8);
                b.push(0);
            })
        });
        assert!(bad.is_err());
    }

    #[test]
    fn cell_triples_give_each_lists_cell() {
        let dims = GridDims::new(Vec2::ZERO, Vec2::new(3.0, 2.0), CELL);
        let rect = |x: Real, y: Real, w: Real| Rect {
            min: Vec2::new(x, y),
            max: Vec2::new(x + w, y + w),
        };
        let a = CellLists::build(&dims, &[rect(0.0, 0.0, 0.1), rect(1.0, 1.0, 1.5)], 0.5);
        let b = CellLists::build(&dims, &[rect(2.5, 0.2, 0.1)], 0.2);
        let c = CellLists::build(&dims, &[], 0.0);
        let t = CellTriples::merge(&a, &b, &c);
        for cell in 0..dims.len() {
            assert_eq!(t.view().get(cell), [a.get(cell), b.get(cell), c.get(cell)]);
        }
        assert_eq!(t.view().get(dims.len()), [&[] as &[u32]; 3]);
        assert!((0..dims.len()).any(|cell| !a.get(cell).is_empty() && !b.get(cell).is_empty()));
    }

    #[test]
    fn cell_lists_bin_with_margin() {
        let dims = GridDims::new(Vec2::ZERO, Vec2::new(2.0, 2.0), CELL);
        let walls = [Rect {
            min: Vec2::new(0.0, 0.0),
            max: Vec2::new(0.1, 0.1),
        }];
        let l = CellLists::build(&dims, &walls, 0.5);
        assert_eq!(l.get(dims.index(Vec2::new(0.55, 0.55))), &[0]);
        assert!(l.get(dims.index(Vec2::new(1.6, 1.6))).is_empty());
    }
}
