// The exact finish's walk, copied verbatim into every solver that polishes: from a guess of the
// active rows to the QP's solution by the steps of a dual active-set method (Goldfarb and
// Idnani, "A numerically stable dual method for solving strictly convex quadratic programs",
// 1983), every answer checked from scratch before it is returned. Plain Rust over the
// generated module's sizes (`NU`, `HORIZON`, `NV`, `NC`, `MAX_ACTIVE`), its constants
// (`POLISH_TOL`, `POLISH_STABLE`, `POLISH_REPAIRS`, `SOFT_FINISH`, `POLISH_DIRECT`,
// `INVERSE_ROWS`), its
// `Finish`, and the problem's kernels, whose signatures are fixed:
//
// - `polish_column(row, column)`: `M_A`'s column of a row, `L^-1 c_i` (`V'c_i` through the
//   eigenbasis), with `c_i` the row of `C` in the decision variable;
// - `polish_half(w)`: `w <- L^-1 w` (`V'w`); `polish_back(w)`: `w <- L^-T w` (`V w`);
// - `polish_unconstrained(q)`: `-(2H)^-1 q` where a dense inverse makes it one product;
// - `polish_direction(row)`: the row's direction `(2H)^-1 c_i`, where `POLISH_DIRECT` says
//   the problem keeps every row's (those of the rows before `INVERSE_ROWS` are rows of the
//   dense inverse);
// - `c_mul(u, cu)`: `C U`; `soft_weights(i)`: `(w1, 2 w2)` of row `i`, `w1` infinite if hard;
// - `row_scale(i)`: `1 / sqrt(c_i'(2H)^-1 c_i)`, the units the walk compares violations in;
//
// and, where the problem tabulates it, the free answer `-(2H)^-1 q` in `Finisher::free`,
// with `scalar.rs`, `dot.rs` and `exact.rs` beside it. mpcgen's own tests compile, lint and
// check it against a dense reference (`emit::polish::tests`).

/// The answer of the equality-constrained QP on a set of rows (see [`Finisher::solve_on`]),
/// written in place: moved out of a returned value, its 2 `MAX_ACTIVE + NV` numbers were
/// copied twice per repair.
struct Answer {
    /// The inputs `U`.
    u: [[Real; NU]; HORIZON],
    /// The multipliers of the set's rows.
    lambda: [Real; MAX_ACTIVE],
    /// Their sign floors ([`sign_floors`]).
    floor: [Real; MAX_ACTIVE],
    /// Whether `u` is a sum of the rows' directions rather than a sweep back
    /// ([`Finisher::solve_on`]).
    direct: bool,
}

/// What one attempt computes once for all the sets it solves: `L^-1 q`, and the answer
/// without active rows that the rows' directions start from.
struct Start {
    /// `L^-1 q`, formed where a set first needs it ([`Start::half`]).
    half: Option<[[Real; NU]; HORIZON]>,
    /// `-(2H)^-1 q`: the problem's where it tabulates it ([`Finisher::free`]), from the dense
    /// inverse where the attempt solved the empty set, else `-L^-T L^-1 q` once a sum of
    /// directions needed it.
    free: Option<[[Real; NU]; HORIZON]>,
    /// `C U_free` of the problem's free answer, formed where a set first needs it: `-m_i'w` of
    /// every row `i`, so that a set answered from directions needs neither `w` nor a product
    /// with it.
    rows: Option<[Real; NC]>,
}

impl Start {
    /// `w = L^-1 q`, a sweep (added to `spent`) the first time an attempt asks for it.
    fn half(&mut self, q: &[[Real; NU]; HORIZON], spent: &mut u64) -> [[Real; NU]; HORIZON] {
        *self.half.get_or_insert_with(|| {
            let mut w = *q;
            polish_half(&mut w);
            *spent += SWEEP_WORK;
            w
        })
    }
}

/// The multiply-adds of one repair on `k` rows that keeps nothing, by the finish's cost
/// model: two sweeps with the factor (or the basis) and one new column, `3 NV^2 / 2`; forming
/// the small system, `NV k^2 / 2`, and applying its answer, `NV k`; factoring it, `k^3 / 6`.
/// A repair runs only where what is left of its attempt's work covers this, and is then
/// charged what it did ([`Finisher::solve_on`] counts it by the same model): the
/// [`Workspace`] keeps the products and factor rows a repair does not change, so most repairs
/// form one row of the system and factor the rows from the first one that changed, a tenth of
/// this on 50 rows. Charged this instead, the chains of masses' cold walks ran out of work
/// halfway and left their QPs to ADMM. A column read from the problem's table costs `NV`, and is
/// charged as a sweep all the same: the budget is in the model's units, whichever way a column
/// is formed.
const fn repair_work(k: usize) -> u64 {
    let (n, k) = (NV as u64, k as u64);
    3 * n * n / 2 + n * k * (k + 2) / 2 + k * k * k / 6
}

/// One sweep with the factor (or product with the basis) by [`repair_work`]'s model.
const SWEEP_WORK: u64 = (NV as u64) * (NV as u64) / 2;

/// Dual steps a walk takes before it changes many rows at once: a walk that has not arrived by
/// then started far from its answer (a cold start, a jump of the reference), and takes up to
/// [`PRIMAL_DUAL_PASSES`] passes of [`Finisher::primal_dual_pass`]. Chosen on the closed loops
/// of the chains of masses and the hover in mpcgen's benchmark: from their cold starts the
/// dual steps alone took 24 to 65 repairs, with the passes after 12 steps 15 to 17; after 8
/// steps the hover's slowest solve took longer, after 16 the chains' (19 to 21 repairs).
const DUAL_STEPS_FIRST: usize = 12;

/// The most primal-dual passes of one attempt (see [`DUAL_STEPS_FIRST`]).
const PRIMAL_DUAL_PASSES: u32 = 8;

/// The primal-dual passes of one attempt ([`Finisher::primal_dual_pass`]).
struct Passes {
    /// Passes taken; [`PRIMAL_DUAL_PASSES`] once no more may be.
    taken: u32,
    /// The set the passes started from, while they may still be rolled back to it.
    before: Option<Active>,
}

impl Passes {
    /// No more passes in this attempt.
    fn stop(&mut self) {
        self.taken = PRIMAL_DUAL_PASSES;
    }

    /// The set the passes started from, where they may still be rolled back to it: a set of
    /// theirs whose rows depend on each other or do not hold. No more passes either way.
    fn roll_back(&mut self) -> Option<Active> {
        self.stop();
        self.before.take()
    }
}

/// Repairs an attempt makes before it forms every answer from the rows' directions
/// (`POLISH_DIRECT`, [`Directions`]). A short walk's sets keep to the sweep back unless
/// every row's direction is a row of the dense inverse, or the attempt has the free answer
/// from the empty set: a table of directions read once does not pay for the sweep of its own
/// that the free answer costs (on the AFTI-16 at N = 10, whose warm solves repair once or
/// twice, directions from the first repair took the p95 solve to 1.12 times as long).
const DIRECT_FROM: usize = 3;

/// Which sets [`Finisher::solve_on`] forms its answer for from the rows' directions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Directions {
    /// None: every answer goes back through the sweep.
    Off,
    /// A set whose rows' directions are all rows of the dense inverse (the rows before
    /// `INVERSE_ROWS`), or any set once the attempt has the free answer.
    FromInverse,
    /// Every set ([`DIRECT_FROM`] repairs on).
    Every,
}

/// The most rows a block join takes in at once ([`Blocks`]). On the AFTI-16's two cold walks
/// at N = 20 that reached them, blocks of up to 8 rows took 25 and 26 repairs, half their
/// blocks refused; of up to 4, 20 and 28, in 0.56-0.74 times the instructions of the 39 dual
/// steps each took before.
const BLOCK_ROWS: usize = 4;

/// Joins of several rows at once, for a walk whose primal-dual pass found no room (it would
/// hold more rows than there are variables): the rows most outside their bounds join
/// together, and their set is kept only where every multiplier keeps its sign. Such a set is
/// a dual step: its multipliers are feasible, and its dual objective is at least the last
/// set's (the last set's multipliers, zero on the new rows, are among those its equality QP
/// maximises over), so blocks walk uphill as single joins do. Where a multiplier has the
/// wrong sign, or the set does not hold its rows, the single join of the row most outside
/// takes its place, and blocks narrow (to one row, and so to single joins for the rest of the
/// attempt); each kept block widens them, up to [`BLOCK_ROWS`].
struct Blocks {
    /// Rows the next join takes in: 0 until a pass finds no room.
    width: usize,
    /// While a block is tried, the set and path of the single join it replaces.
    single: Option<(Active, Path)>,
}

impl Blocks {
    /// Joins of more than one row from now on.
    fn start(&mut self) {
        self.width = self.width.max(2);
    }

    /// The single join in place of the block tried, if one is: narrower blocks after it.
    fn refuse(&mut self) -> Option<(Active, Path)> {
        let single = self.single.take();
        if single.is_some() {
            self.width = (self.width / 2).max(1);
        }
        single
    }

    /// The block tried, if one is, is kept: wider blocks after it.
    fn keep(&mut self) {
        if self.single.take().is_some() {
            self.width = (2 * self.width).min(BLOCK_ROWS);
        }
    }
}

/// What the exact finish remembers within one solve.
#[derive(Clone, Copy, Debug)]
struct Polishing {
    /// The fingerprint of the last iteration's guess.
    seen: u64,
    /// Iterations it has stayed the same.
    stable: u32,
    /// The last guess tried, if any: the same guess gives the same answer.
    tried: Option<u64>,
}

impl Polishing {
    /// At the start of a solve.
    const START: Polishing = Polishing {
        seen: 0,
        stable: 0,
        tried: None,
    };

    /// Records this iteration's guess; whether to try it: when `now` (ADMM met its tolerance
    /// or the budget is spent) or once it has held for [`POLISH_STABLE`] iterations, and never
    /// twice.
    fn due(&mut self, guess: u64, now: bool) -> bool {
        self.stable = if guess == self.seen {
            self.stable + 1
        } else {
            1
        };
        self.seen = guess;
        let due = (now || self.stable >= POLISH_STABLE) && self.tried != Some(guess);
        if due {
            self.tried = Some(guess);
        }
        due
    }
}

/// The active-set guess of an ADMM iterate `(z, y)` with `inv_rho = 1 / rho` (see
/// [`side_of`]).
fn iterate_guess(
    z: &[Real; NC],
    y: &[Real; NC],
    inv_rho: Real,
    lo: &[Real; NC],
    hi: &[Real; NC],
) -> (u64, Option<Active>) {
    guess_by(|i| side_of(z[i], y[i] * inv_rho, lo[i], hi[i]))
}

/// The guess of a solve before its rows are computed: the rows whose shifted multiplier `y`
/// is not zero, at the (finite) bound of its sign. After a polished solve that is the previous
/// active set, one stage on; after a cold start, no row.
fn shifted_guess(y: &[Real; NC], lo: &[Real; NC], hi: &[Real; NC]) -> (u64, Option<Active>) {
    guess_by(|i| {
        if y[i] > 0.0 && hi[i] < Real::INFINITY {
            1
        } else if y[i] < 0.0 && lo[i] > Real::NEG_INFINITY {
            -1
        } else {
            0
        }
    })
}

/// The rows `side` puts at a bound (`1` upper, `-1` lower), `None` when they are more than
/// [`MAX_ACTIVE`], and their fingerprint: equal guesses give equal fingerprints, and a rare
/// collision of two different ones only skips one attempt.
fn guess_by(side: impl Fn(usize) -> i8) -> (u64, Option<Active>) {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let (mut set, mut fits) = (Active::EMPTY, true);
    for i in 0..NC {
        let side = side(i);
        if side != 0 {
            h = (h ^ (2 * i as u64 + u64::from(side > 0))).wrapping_mul(0x0100_0000_01b3);
            fits &= set.push(i, side > 0);
        }
    }
    (h, fits.then_some(set))
}

/// A set of rows taken as active, each at its upper or lower bound.
#[derive(Clone, Copy, Debug)]
struct Active {
    /// The rows, the first `k` in use.
    rows: [usize; MAX_ACTIVE],
    /// Whether each is at its upper bound.
    upper: [bool; MAX_ACTIVE],
    /// Rows in use.
    k: usize,
}

impl Active {
    /// No row.
    const EMPTY: Active = Active {
        rows: [0; MAX_ACTIVE],
        upper: [false; MAX_ACTIVE],
        k: 0,
    };

    /// Rows in use, provably at most `MAX_ACTIVE`.
    fn len(&self) -> usize {
        if self.k < MAX_ACTIVE {
            self.k
        } else {
            MAX_ACTIVE
        }
    }

    /// Adds `row`; false when the set is full.
    fn push(&mut self, row: usize, upper: bool) -> bool {
        // `get_mut`, not indexing: the optimiser then proves this panic-free.
        match (self.rows.get_mut(self.k), self.upper.get_mut(self.k)) {
            (Some(r), Some(u)) => {
                *r = row;
                *u = upper;
                self.k += 1;
                true
            }
            _ => false,
        }
    }

    /// The set without its `a`-th row.
    fn without(&self, a: usize) -> Active {
        let k = self.len();
        Active {
            rows: without_entry(&self.rows, a),
            upper: without_entry(&self.upper, a),
            k: if a < k { k - 1 } else { k },
        }
    }

    /// The set with its `a`-th row moved to the end.
    fn moved_to_end(&self, a: usize) -> Active {
        let mut moved = self.without(a);
        if let (Some(&row), Some(&upper)) = (self.rows.get(a), self.upper.get(a)) {
            moved.push(row, upper);
        }
        moved
    }

    /// Multiplier `lambda[a]` of the set's `a`-th row signed so that positive is the wrong sign
    /// for its bound (an upper bound's multiplier is at least 0).
    #[inline(always)]
    fn wrong_way(&self, a: usize, lambda: &[Real; MAX_ACTIVE]) -> Real {
        if self.upper[a] { -lambda[a] } else { lambda[a] }
    }

    /// Whether `row` is in the set.
    fn contains(&self, row: usize) -> bool {
        self.rows.iter().take(self.len()).any(|&r| r == row)
    }

    /// The same rows at the same bounds, those `work` holds first and in its order, then the
    /// others in this set's. A guess lists its rows by index, a walk leaves them in the order
    /// they joined: in the workspace's order their columns, products and factor rows are
    /// kept, where by index the factor was built anew from the first row out of place (on the
    /// AFTI-16 at N = 20 the first warm solve after a cold walk, on 40 rows, took 23-27 µs
    /// where the next took 7; in the workspace's order 9-10).
    fn in_order_of(&self, work: &Workspace) -> Active {
        // Most warm solves guess the set the last one ended on, already in this order.
        let k = self.len();
        if self.rows.iter().zip(&work.rows).take(k).all(|(a, b)| a == b) {
            return *self;
        }
        let mut side = [0i8; NC];
        for (&row, &upper) in self.rows.iter().zip(&self.upper).take(k) {
            if let Some(s) = side.get_mut(row) {
                *s = if upper { 1 } else { -1 };
            }
        }
        // Next most, the same rows in another order (a guess lists them by index): where the
        // first `k` rows the workspace holds are `k` different rows of the set, they are the
        // set. Each is marked (`+-2`) as it is met, so that a row met twice fails.
        let mut ordered = Active {
            rows: work.rows,
            upper: [false; MAX_ACTIVE],
            k: 0,
        };
        if work.held >= k {
            for (upper, &row) in ordered.upper.iter_mut().zip(&work.rows).take(k) {
                let Some(s) = side.get_mut(row).filter(|s| s.abs() == 1) else {
                    break;
                };
                *upper = *s > 0;
                *s *= 2;
                ordered.k += 1;
            }
        }
        if ordered.k == k {
            return ordered;
        }
        for &row in work.rows.iter().take(ordered.k) {
            if let Some(s) = side.get_mut(row) {
                *s /= 2;
            }
        }
        let mut ordered = Active::EMPTY;
        let held = work.rows.iter().take(work.held);
        for &row in held.chain(self.rows.iter().take(k)) {
            // Not a let chain: the generated code must build in crates of any edition.
            let Some(s) = side.get_mut(row) else {
                continue;
            };
            if *s != 0 {
                ordered.push(row, *s > 0);
                *s = 0;
            }
        }
        ordered
    }
}

/// A block join ([`Blocks`]) on `set`, whose last row joins: the rows most outside their
/// bounds after it, `C U` at `cu` and `z` its clamp, in the units of [`row_scale`], up to
/// `width - 1` more and `NV` rows in all; `None` where that adds none.
#[inline(never)]
fn widened(
    set: &Active,
    width: usize,
    cu: &[Real; NC],
    z: &[Real; NC],
    hi: &[Real; NC],
) -> Option<Active> {
    if width < 2 {
        return None;
    }
    let mut wide = *set;
    let mut taken = [false; NC];
    for &row in set.rows.iter().take(set.len()) {
        if let Some(t) = taken.get_mut(row) {
            *t = true;
        }
    }
    for _ in 1..width {
        let (mut most, mut next) = (0.0, NC);
        for i in 0..NC {
            let over = outside_by(cu[i], z[i]) * row_scale(i);
            if !taken[i] && over > most {
                (most, next) = (over, i);
            }
        }
        let (Some(t), Some(&c), Some(&h)) = (taken.get_mut(next), cu.get(next), hi.get(next)) else {
            break;
        };
        if wide.len() >= NV || !wide.push(next, c > h) {
            break;
        }
        *t = true;
    }
    (wide.len() > set.len()).then_some(wide)
}

/// Moves `x[a]` to `x[end - 1]`, the entries between one place up (nothing where `a..end`
/// is not within `x`).
fn to_end<T: Copy>(x: &mut [T], a: usize, end: usize) {
    // Not `rotate_left`, whose general algorithm the optimiser does not prove panic-free.
    // Entries that are columns move as one block: one by one, each was a call to `memcpy`
    // (the AFTI-16's warm solves took 1.03 times as long); numbers move in a loop, which the
    // compiler keeps inline (as a block, through a call, the quadcopter's took 1.02 times).
    let Some(part) = x.get_mut(a..end) else {
        return;
    };
    let Some(&moved) = part.first() else {
        return;
    };
    if core::mem::size_of::<T>() > 16 {
        part.copy_within(1.., 0);
    } else {
        for i in 1..part.len() {
            part[i - 1] = part[i];
        }
    }
    if let Some(last) = part.last_mut() {
        *last = moved;
    }
}

/// `x` without its entry `a`, the later ones moved up: the rows of an [`Active`] set and the
/// multipliers that go with them.
fn without_entry<T: Copy + Default>(x: &[T; MAX_ACTIVE], a: usize) -> [T; MAX_ACTIVE] {
    let mut rest = [T::default(); MAX_ACTIVE];
    for (r, (_, &v)) in rest
        .iter_mut()
        .zip(x.iter().enumerate().filter(|&(b, _)| b != a))
    {
        *r = v;
    }
    rest
}

/// How far row value `c` is from `z`, its clamp to the row's bounds, beyond the finish's
/// tolerance `POLISH_TOL (1 + |c|)`: positive where the row is outside its bounds.
#[inline(always)]
fn outside_by(c: Real, z: Real) -> Real {
    abs(c - z) - POLISH_TOL * (1.0 + abs(c))
}

/// `x` from entry `from` on (empty past its end).
#[inline(always)]
fn tail(x: &[Real], from: usize) -> &[Real] {
    x.get(from..).unwrap_or(&[])
}

/// Whether soft row `row` is beyond its bound (never where no row is soft).
#[inline(always)]
fn is_beyond(beyond: &[bool; NC], row: usize) -> bool {
    SOFT_FINISH && beyond.get(row).copied().unwrap_or(false)
}

/// Marks soft row `row` as beyond its bound or not.
#[inline(always)]
fn set_beyond(beyond: &mut [bool; NC], row: Option<&usize>, to: bool) {
    if let Some(b) = row.and_then(|&row| beyond.get_mut(row)) {
        *b = to;
    }
}

/// What the exact finish keeps from one repair, and one solve, to the next: the columns of
/// `M_A`, their products, and the factor of the small system. A column depends on its row
/// alone, a product on two columns, and row `a` of the factor on the products of the rows up
/// to `a` (and on which of them are soft rows beyond their bounds): so a row that joins at the
/// end costs one column, `a` products and one factor row, and one that leaves an update of the
/// factor rows after it ([`Workspace::rotate_out`]). Kept parts are the parts computed anew,
/// to the bit, but for that update, which is to rounding.
#[derive(Clone, Copy, Debug)]
struct Workspace {
    /// `M_A`'s columns `L^-1 c_i`.
    columns: [[[Real; NU]; HORIZON]; MAX_ACTIVE],
    /// The row of each of `columns` (`NC` for none).
    rows: [usize; MAX_ACTIVE],
    /// Where each of `columns` may first be nonzero, a multiple of 4: an input row's column
    /// `L^-1 e_i` is zero above entry `i`, so its products skip those entries, whole chunks of
    /// [`dot`]'s four sums, whose terms are exact zeros (the same bits as the full products).
    lead: [usize; MAX_ACTIVE],
    /// The products `m_c'm_a` of the columns above the diagonal (`c < a`); the factor of the
    /// small system on and below it.
    gram: [[Real; MAX_ACTIVE]; MAX_ACTIVE],
    /// The products `m_a'm_a`.
    squares: [Real; MAX_ACTIVE],
    /// Whether each factor row was built for a soft row beyond its bound.
    beyond: [bool; MAX_ACTIVE],
    /// The products `m_a'w` of the columns with `w = L^-1 q` of this attempt.
    along: [Real; MAX_ACTIVE],
    /// The columns `0..known` have their products in place.
    known: usize,
    /// The rows `0..factored` of the factor are in place.
    factored: usize,
    /// The columns `0..dotted` have their `along` in place.
    dotted: usize,
    /// The slots `0..held` may hold a column; the rest never did (their row is `NC`), so a
    /// search for a kept column stops there, not at `MAX_ACTIVE`.
    held: usize,
}

impl Workspace {
    /// Nothing computed.
    const EMPTY: Workspace = Workspace {
        columns: [[[0.0; NU]; HORIZON]; MAX_ACTIVE],
        rows: [NC; MAX_ACTIVE],
        lead: [0; MAX_ACTIVE],
        gram: [[0.0; MAX_ACTIVE]; MAX_ACTIVE],
        squares: [0.0; MAX_ACTIVE],
        beyond: [false; MAX_ACTIVE],
        along: [0.0; MAX_ACTIVE],
        known: 0,
        factored: 0,
        dotted: 0,
        held: 0,
    };

    /// Entry `(i, j)` of `gram` (0 outside it).
    fn at(&self, i: usize, j: usize) -> Real {
        self.gram
            .get(i)
            .and_then(|row| row.get(j))
            .copied()
            .unwrap_or(0.0)
    }

    /// Sets entry `(i, j)` of `gram` (nothing outside it).
    fn put(&mut self, i: usize, j: usize, v: Real) {
        if let Some(e) = self.gram.get_mut(i).and_then(|row| row.get_mut(j)) {
            *e = v;
        }
    }

    /// The product of columns `i != j`, kept above the diagonal.
    fn product(&mut self, i: usize, j: usize) -> Option<&mut Real> {
        let (r, c) = if i < j { (i, j) } else { (j, i) };
        self.gram.get_mut(r).and_then(|row| row.get_mut(c))
    }

    /// Moves the column in slot `a` to slot `end - 1`, those between one slot up, as when row
    /// `a` of the set leaves it (or goes to its end): the products move with their columns,
    /// and the factor of the rows after `a` is updated for the loss of row `a`, not built
    /// anew: `O(f^2)` for `f` factored rows instead of `O(f^3)`. Writing the factor `L D L'`
    /// with `L = [L11 0 0; l' 1 0; L31 m L33]` and pivot `d` of row `a`, the factor without row
    /// and column `a` is `L = [L11 0; L31 T]` with `T E T' = L33 D33 L33' + d m m'`, a
    /// rank-one update with a positive weight, square-root free (method C1 of P. E. Gill,
    /// G. H. Golub, W. Murray and M. A. Saunders, "Methods for modifying matrix
    /// factorizations", Mathematics of Computation, 1974): one division per column. The answer
    /// is the same to rounding, not to the bit. The moved column keeps its entries, not its
    /// products.
    // Out of line, as the walk's other rare steps are (see `Finisher::polish`).
    #[inline(never)]
    fn rotate_out(&mut self, a: usize, end: usize) {
        let end = end.min(self.held).min(MAX_ACTIVE);
        if a >= end || end - a < 2 {
            return;
        }
        to_end(&mut self.columns, a, end);
        to_end(&mut self.rows, a, end);
        to_end(&mut self.lead, a, end);
        to_end(&mut self.beyond, a, end);
        let dotted = self.dotted.min(end);
        to_end(&mut self.along, a, dotted);
        self.dotted = if dotted > a { dotted - 1 } else { dotted };
        let known = self.known.min(end);
        if known > a {
            to_end(&mut self.squares, a, known);
            // Column d > a moves to d - 1, and with it its products above the diagonal.
            for d in a + 1..known {
                for c in (0..d).filter(|&c| c != a) {
                    let v = self.at(c, d);
                    self.put(if c > a { c - 1 } else { c }, d - 1, v);
                }
            }
        }
        self.known = if known > a { known - 1 } else { known };
        let f = self.factored.min(end);
        if f > a {
            // Rows after `a` move up one, their entries right of column `a` one left; `m`, the
            // entries in column `a`, then goes into the trailing block with the weight of
            // pivot `a`.
            let mut weight = self.at(a, a);
            let mut m = [0.0; MAX_ACTIVE];
            for i in a + 1..f {
                if let Some(v) = m.get_mut(i - 1) {
                    *v = self.at(i, a);
                }
                for j in (0..i + 1).filter(|&j| j != a) {
                    let v = self.at(i, j);
                    self.put(i - 1, if j > a { j - 1 } else { j }, v);
                }
            }
            for j in a..f - 1 {
                let (pivot, mj) = (self.at(j, j), m.get(j).copied().unwrap_or(0.0));
                let updated = pivot + weight * mj * mj;
                let inverse = 1.0 / updated;
                let gain = mj * weight * inverse;
                weight *= pivot * inverse;
                self.put(j, j, updated);
                for i in j + 1..f - 1 {
                    let Some(mi) = m.get_mut(i) else {
                        break;
                    };
                    let l = self.at(i, j);
                    *mi -= mj * l;
                    self.put(i, j, l + gain * *mi);
                }
            }
        }
        self.factored = if f > a { f - 1 } else { f };
    }

    /// Swaps columns `a < b`, with their products where both are known; the factor from `a`
    /// on must be rebuilt.
    // Out of line, as the walk's other rare steps are (see `Finisher::polish`).
    #[inline(never)]
    fn swap(&mut self, a: usize, b: usize) {
        if a >= b || b >= MAX_ACTIVE {
            return;
        }
        self.columns.swap(a, b);
        self.rows.swap(a, b);
        self.lead.swap(a, b);
        if b < self.dotted {
            self.along.swap(a, b);
        } else {
            self.dotted = self.dotted.min(a);
        }
        let known = if self.known < MAX_ACTIVE {
            self.known
        } else {
            MAX_ACTIVE
        };
        if b < known {
            // The products with a third column c trade places; m_a'm_b stays.
            for c in 0..known {
                if c == a || c == b {
                    continue;
                }
                let (with_a, with_b) = (self.product(c, a).copied(), self.product(c, b).copied());
                if let (Some(v), Some(with_b)) = (self.product(c, a), with_b) {
                    *v = with_b;
                }
                if let (Some(v), Some(with_a)) = (self.product(c, b), with_a) {
                    *v = with_a;
                }
            }
            self.squares.swap(a, b);
        } else {
            self.known = self.known.min(a);
        }
        self.factored = self.factored.min(a);
    }
}

/// The exact finish's view of a solver: its workspace, the QP's data and the iterate that a
/// passing answer replaces.
///
/// With `L L' = 2H` precomputed and `M_A = L^-1 C_A'` built one active row at a time, the
/// multipliers solve `(M_A' M_A) lambda = -b_A - M_A' L^-1 q` and the answer is
/// `U = -L^-T (L^-1 q + M_A lambda)`, which meets stationarity `2H U + q + C_A' lambda = 0` by
/// construction.
///
/// A soft row of the guess is either at its bound, an equality row whose multiplier must stay
/// within `w1` (the slope of the penalty there), or beyond it (`beyond`), where its multiplier
/// is the penalty's slope `+-(w1 + 2 w2 e)` at the violation `e`: the `w1` part is a known force
/// `+-w1 c_i`, folded into `q`, and the rest `mu = +-2 w2 e` solves the row
/// `c_i'U = b_i + mu / (2 w2)`, which adds `1 / (2 w2)` to its diagonal of the small system
/// (with `w2 = 0`, `mu = 0` and the row drops out). With the violation as a slack `s >= 0`,
/// these are the states of an active set over `(U, s)`: a row at its bound whose multiplier
/// exceeds `w1` is the slack's bound with a multiplier of the wrong sign, and goes beyond; a
/// row beyond whose violation turns negative is the slack's bound violated, and comes back.
/// So each competes with the other repairs on the same measure, one change per repair.
struct Finisher<'a> {
    /// The columns, products and factor kept from earlier repairs.
    work: &'a mut Workspace,
    /// The QP's linear term `q`.
    q: &'a [[Real; NU]; HORIZON],
    /// `-(2H)^-1 q`, where the problem forms it from a table of its data: with it, a set the
    /// rows' directions answer takes no sweep (`None` elsewhere).
    free: Option<&'a [[Real; NU]; HORIZON]>,
    /// The rows' lower bounds.
    lo: &'a [Real; NC],
    /// The rows' upper bounds.
    hi: &'a [Real; NC],
    /// The iterate's `U`, replaced by a passing answer, as are the three below.
    u: &'a mut [[Real; NU]; HORIZON],
    /// The iterate's `z`.
    z: &'a mut [Real; NC],
    /// The iterate's `C U`.
    cu: &'a mut [Real; NC],
    /// The iterate's multipliers, which also say which soft rows start beyond their bounds.
    y: &'a mut [Real; NC],
    /// What the walk hands out where it ends [`Finish::Infeasible`].
    conflict: &'a mut Option<Conflict>,
}

/// Where the walk finds that the rows cannot all hold: the proof, for the solver's certificate
/// test, and the plan it had reached.
struct Conflict {
    /// The direction in which the multipliers grow without bound.
    ray: [Real; NC],
    /// The last answer on the walk's way: the QP's minimiser with only the rows of its set,
    /// which it meets; a plan for the actuator that holds the rows the walk took in.
    plan: [[Real; NU]; HORIZON],
}

impl Finisher<'_> {
    /// The exact finish on the guess `set`: `||C U - z||^2` of the polished answer, which then
    /// replaces `U`, `z`, `C U` and `y`. A guess whose answer misses a bound by more than
    /// `POLISH_TOL` relative, or has a multiplier of the wrong sign, is repaired up to
    /// [`POLISH_REPAIRS`] times, one row at a time: while a multiplier has the wrong sign, the
    /// row most so leaves the set; then, as in a dual active-set method, the row furthest
    /// outside its bounds joins, and on the way to its bound the first multiplier to reach its
    /// limit stops the step and its row leaves ([`partial_step`], [`Finisher::make_room`]), so
    /// the multipliers keep their signs and the set does not cycle. A walk that has not arrived
    /// after [`DUAL_STEPS_FIRST`] repairs takes up to [`PRIMAL_DUAL_PASSES`] passes that change
    /// every such row at once ([`Finisher::primal_dual_pass`]), rolled back to where they
    /// started if their set does not hold its rows. Changing nothing, why not
    /// when the rows cannot all hold ([`Finish::Infeasible`], the proof in `conflict`), no set
    /// passes ([`Finish::Refused`]), one would have more than [`MAX_ACTIVE`] rows
    /// ([`Finish::NoRoom`]) or the repairs or the work `left` run out ([`Finish::Budget`]).
    /// Each repair adds one to `repairs`. The rare steps (a row made room for, a pass, a row
    /// rotated out or swapped, a block widened, an answer from directions) are out of line:
    /// inlined, they grew this function past the instruction cache's 32 kB, and the AFTI-16's
    /// warm solves on 20 rows at N = 10 took 1.08-1.12 times as long (1.01-1.03 so).
    fn polish(
        &mut self,
        mut set: Active,
        left: &mut u64,
        repairs: &mut u32,
    ) -> Result<Real, Finish> {
        // A violated soft row's multiplier is above w1 (the z step makes it so), a hard row's
        // w1 is infinite.
        let mut beyond = [false; NC];
        if SOFT_FINISH {
            for (i, b) in beyond.iter_mut().enumerate() {
                *b = abs(self.y[i]) > soft_weights(i).0;
            }
        }
        set = set.in_order_of(self.work);
        let mut path: Option<Path> = None;
        // Soft rows keep to the dual steps, whose states the passes do not track.
        let all_hard = !SOFT_FINISH || (0..NC).all(|i| soft_weights(i).0 == Real::INFINITY);
        let mut passes = Passes {
            taken: 0,
            before: None,
        };
        // `L^-1 q`, the same for every set: one sweep per attempt, not one per repair; so no
        // product with an earlier attempt's is kept.
        let mut start = Start {
            half: None,
            free: self.free.copied(),
            rows: None,
        };
        self.work.dotted = 0;
        // The last set's answer; its plan, that of the last set solved, for a conflict.
        let mut answer = Answer {
            u: *self.u,
            lambda: [0.0; MAX_ACTIVE],
            floor: [0.0; MAX_ACTIVE],
            direct: false,
        };
        // The same set solved again with every row through the sweep back, which is not a
        // repair: its answer with the problem's directions did not hold its rows.
        let mut again = false;
        let mut blocks = Blocks {
            width: 0,
            single: None,
        };
        for repair in 0..=POLISH_REPAIRS {
            // Run only where what is left covers a repair that keeps nothing, so no attempt
            // spends more than it was given; charged what it did.
            if repair_work(set.len()) > *left {
                return Err(Finish::Budget);
            }
            if repair > 0 && !again {
                *repairs = repairs.saturating_add(1);
            }
            let mut spent = 0;
            let direct = if !POLISH_DIRECT || again {
                Directions::Off
            } else if repair >= DIRECT_FROM {
                Directions::Every
            } else {
                Directions::FromInverse
            };
            again = false;
            let solved = self.solve_on(&set, &beyond, &mut start, direct, &mut answer, &mut spent);
            *left = left.saturating_sub(spent);
            match solved {
                Ok(()) => {}
                // A block with a row that depends on others: the single join instead.
                Err(_) if blocks.single.is_some() => {
                    if let Some((one, on)) = blocks.refuse() {
                        (set, path) = (one, Some(on));
                    }
                    continue;
                }
                // A set of the passes with a row that depends on others (a pass takes in every
                // violated row, more than the QP has independent ones): back to where they
                // started, as for a set that does not hold its rows below, rather than one
                // repair for each row too many.
                Err(_) if path.is_none() && passes.before.is_some() => {
                    set = passes.roll_back().unwrap_or(set);
                    continue;
                }
                Err(dependent) => match self.make_room(set, dependent, path.take(), &mut beyond) {
                    Ok(next) => {
                        (set, path) = next;
                        // Dependent rows are the dual steps' to sort out: a pass would put
                        // the row back.
                        passes.stop();
                        continue;
                    }
                    Err(ray) => {
                        *self.conflict = Some(Conflict {
                            ray,
                            plan: answer.u,
                        });
                        return Err(Finish::Infeasible);
                    }
                },
            }
            let Answer {
                u,
                lambda,
                floor,
                direct: used,
            } = &answer;
            let k = set.len();
            let wrong_sign = |a: usize| set.wrong_way(a, lambda) > floor[a];
            if blocks.single.is_some() && (0..k).any(wrong_sign) {
                if let Some((one, on)) = blocks.refuse() {
                    (set, path) = (one, Some(on));
                }
                continue;
            }
            if let Some(on) = path.take() {
                match partial_step(&mut set, &on, lambda, floor, &mut beyond) {
                    Step::Arrived => {}
                    Step::Stopped(on) => {
                        path = Some(on);
                        continue;
                    }
                    Step::Left => continue,
                }
            }
            let mut cu = [0.0; NC];
            c_mul(u, &mut cu);
            // One change per repair: the multiplier most of the wrong sign leaves, else the row
            // most outside its bounds joins. `goes_beyond`, `coming` (the index of a soft row
            // that comes back, `k` for none): the change is a soft row's state instead.
            let (mut worst_sign, mut leaving) = (0.0, k);
            let (mut goes_beyond, mut coming) = (false, k);
            for a in 0..k {
                if is_beyond(&beyond, set.rows[a]) {
                    continue;
                }
                let wrong = set.wrong_way(a, lambda);
                if wrong > floor[a] && wrong > worst_sign {
                    (worst_sign, leaving, goes_beyond) = (wrong, a, false);
                }
                if SOFT_FINISH {
                    // A soft row at its bound whose multiplier exceeds `w1` goes beyond it.
                    let over = -wrong - soft_weights(set.rows[a]).0;
                    if over > floor[a] && over > worst_sign {
                        (worst_sign, leaving, goes_beyond) = (over, a, true);
                    }
                }
            }
            // Active rows at their bounds (else the multipliers are not the answer's).
            let off_bound = (0..k).any(|a| {
                let row = set.rows[a];
                match (cu.get(row), self.lo.get(row), self.hi.get(row)) {
                    _ if is_beyond(&beyond, row) => false,
                    (Some(&c), Some(&lo), Some(&hi)) => {
                        let at = if set.upper[a] { hi } else { lo };
                        !(abs(c - at) <= POLISH_TOL * (1.0 + abs(c)))
                    }
                    _ => true,
                }
            });
            if off_bound {
                if let Some((one, on)) = blocks.refuse() {
                    (set, path) = (one, Some(on));
                    continue;
                }
                // The problem's directions are a dense inverse's, accurate to about cond(H)
                // machine epsilons, the sweeps to rounding: where they are not enough, the
                // sweeps decide.
                if *used {
                    again = true;
                    continue;
                }
                // A set of the passes too ill-conditioned to hold its rows: the dual steps
                // go on from the set the passes started from.
                if let Some(back) = passes.roll_back() {
                    (set, path) = (back, None);
                    continue;
                }
                return Err(Finish::Refused);
            }
            blocks.keep();
            let (mut primal, mut worst_row, mut joining) = (0.0, 0.0, NC);
            let mut z = [0.0; NC];
            for i in 0..NC {
                let c = cu[i];
                z[i] = if SOFT_FINISH && beyond[i] && set.contains(i) {
                    c
                } else {
                    clamp(c, self.lo[i], self.hi[i])
                };
                let r = c - z[i];
                if r.is_nan() {
                    return Err(Finish::Refused);
                }
                primal += r * r;
                // In the units of the row's dual step (`row_scale`), not of its bound.
                let excess = outside_by(c, z[i]) * row_scale(i);
                if excess > worst_row {
                    (worst_row, joining) = (excess, i);
                }
            }
            if SOFT_FINISH {
                // A soft row beyond its bound that is within it comes back.
                for a in 0..k {
                    let row = set.rows[a];
                    if is_beyond(&beyond, row) {
                        let (Some(&c), Some(&lo), Some(&hi)) =
                            (cu.get(row), self.lo.get(row), self.hi.get(row))
                        else {
                            return Err(Finish::Refused);
                        };
                        let within = ((if set.upper[a] { hi - c } else { c - lo })
                            - POLISH_TOL * (1.0 + abs(c)))
                            * row_scale(row);
                        if within > worst_row {
                            (worst_row, joining, coming) = (within, row, a);
                        }
                    }
                }
            }
            if all_hard
                && path.is_none()
                && repair >= DUAL_STEPS_FIRST
                && passes.taken < PRIMAL_DUAL_PASSES
                && (leaving < k || joining < NC)
            {
                match self.primal_dual_pass(&set, lambda, floor, &cu, &z) {
                    Some(next) => {
                        if passes.taken == 0 {
                            passes.before = Some(set);
                        }
                        passes.taken += 1;
                        set = next;
                        continue;
                    }
                    // A first pass with no room: block joins instead of passes.
                    None if passes.before.is_none() => {
                        passes.stop();
                        blocks.start();
                    }
                    // A set its rows' number shows dependent: back to where the passes
                    // started, as for one whose factor shows it (above), without solving it.
                    None => {
                        if let Some(back) = passes.roll_back() {
                            set = back;
                            continue;
                        }
                    }
                }
            }
            if leaving < k {
                if goes_beyond {
                    set_beyond(&mut beyond, set.rows.get(leaving), true);
                } else {
                    set = set.without(leaving);
                }
            } else if joining < NC {
                if coming < k {
                    // It joins as the last row, stepping from the multiplier it had beyond.
                    set_beyond(&mut beyond, Some(&joining), false);
                    set = set.moved_to_end(coming);
                    let mut mu = *lambda;
                    to_end(&mut mu, coming, k);
                    path = Some(Path {
                        mu,
                        returning: true,
                    });
                } else {
                    let upper = cu
                        .get(joining)
                        .zip(self.hi.get(joining))
                        .is_some_and(|(c, h)| c > h);
                    if set.contains(joining) {
                        if let Some(back) = passes.roll_back() {
                            (set, path) = (back, None);
                            continue;
                        }
                        return Err(Finish::Refused);
                    }
                    if !set.push(joining, upper) {
                        return Err(Finish::NoRoom);
                    }
                    let on = Path {
                        mu: *lambda,
                        returning: false,
                    };
                    match widened(&set, blocks.width, &cu, &z, self.hi) {
                        Some(wide) => {
                            blocks.single = Some((set, on));
                            set = wide;
                        }
                        None => path = Some(on),
                    }
                }
            } else {
                *self.y = [0.0; NC];
                for (&row, &l) in set.rows.iter().zip(lambda).take(k) {
                    if let Some(v) = self.y.get_mut(row) {
                        *v = l;
                    }
                }
                *self.z = z;
                *self.u = *u;
                *self.cu = cu;
                return Ok(primal);
            }
        }
        Err(Finish::Budget)
    }

    /// One pass of the primal-dual active-set method (M. Hintermüller, K. Ito and K. Kunisch,
    /// "The primal-dual active set strategy as a semismooth Newton method", SIAM Journal on
    /// Optimization, 2002): the set without every row whose multiplier is of the wrong sign
    /// past its floor, with every row outside its bounds by more than `POLISH_TOL` at the
    /// bound it violates (as many as fit in [`MAX_ACTIVE`]), from the answer `lambda`, `cu`
    /// on `set` and `z`, the rows `cu` clamped to their bounds. It changes every row a dual
    /// step would change one at a time, so a walk far from its answer arrives in a few passes;
    /// it can cycle, so only [`PRIMAL_DUAL_PASSES`] are taken, and the dual steps go on from
    /// where they end. `None` where the pass would hold more rows than there are variables:
    /// such rows depend on each other, and solved, the set would only be rolled back (on the
    /// AFTI-16's cold walks at N = 20, 41 rows on 40 variables, whose columns' products and
    /// factor cost a fifth of the walk).
    // Out of line, as the walk's other rare steps are (see `Finisher::polish`).
    #[inline(never)]
    fn primal_dual_pass(
        &self,
        set: &Active,
        lambda: &[Real; MAX_ACTIVE],
        floor: &[Real; MAX_ACTIVE],
        cu: &[Real; NC],
        z: &[Real; NC],
    ) -> Option<Active> {
        let mut next = Active::EMPTY;
        for a in 0..set.len() {
            if !(set.wrong_way(a, lambda) > floor[a]) {
                next.push(set.rows[a], set.upper[a]);
            }
        }
        for i in 0..NC {
            if outside_by(cu[i], z[i]) > 0.0 && !next.push(i, cu[i] > self.hi[i]) {
                break;
            }
        }
        (next.len() <= NV).then_some(next)
    }

    /// Room for row `j` of `set`, which depends on the rows before it (so the small system is
    /// singular), and the multipliers on the way. When `j` is joining, on `path`, the step of
    /// a dual active-set method without a primal part: its multiplier grows (a returning soft
    /// row's shrinks toward zero), the others move along the dependence
    /// `c_j = sum_p alpha_p c_p` so that stationarity still holds, and the first to reach its
    /// bound's limit (zero, or a soft row's `w1`) gives way; a returning row whose own
    /// multiplier reaches zero first is within its bound and leaves. With no such row the
    /// multipliers grow without bound along a direction `dy` with `C' dy = 0` that weighs the
    /// violated row against bounds the others hold (Goldfarb and Idnani's test): the rows
    /// cannot all hold, and the finish gives up with `dy` (`Err`). Otherwise row `j` adds
    /// nothing the others do not say, and leaves.
    #[allow(
        clippy::result_large_err,
        reason = "the solver allocates nothing: the ray is returned by value, once per solve at most"
    )]
    // Out of line, as the walk's other rare steps are (see `Finisher::polish`).
    #[inline(never)]
    fn make_room(
        &self,
        set: Active,
        j: usize,
        path: Option<Path>,
        beyond: &mut [bool; NC],
    ) -> Result<(Active, Option<Path>), [Real; NC]> {
        let Some(Path { mut mu, returning }) = path.filter(|_| j + 1 == set.len()) else {
            return Ok((set.without(j), None));
        };
        let j = if j < MAX_ACTIVE { j } else { MAX_ACTIVE };
        let alpha = dependence(&self.work.gram, j);
        let big = max_abs(alpha.iter().take(j));
        // Multipliers and rows signed so that each bound is `n_p'U <= b_p`, `mu_p >= 0`.
        let side = |upper: bool| if upper { 1.0 } else { -1.0 };
        let own = side(set.upper.get(j).copied().unwrap_or(false));
        let joined = if returning { -own } else { own };
        let (mut step, mut blocking) = (Real::INFINITY, j);
        let mut switch = false;
        for p in 0..j {
            if is_beyond(beyond, set.rows[p]) {
                continue;
            }
            let (r, m) = (
                joined * side(set.upper[p]) * alpha[p],
                side(set.upper[p]) * mu[p],
            );
            if r > POLISH_TOL * big && m / r < step {
                (step, blocking) = (m / r, p);
                switch = false;
            }
            if SOFT_FINISH {
                // A soft row's multiplier reaching `w1` also blocks.
                let w1 = soft_weights(set.rows[p]).0;
                if -r > POLISH_TOL * big && (w1 - m) / -r < step {
                    (step, blocking, switch) = ((w1 - m) / -r, p, true);
                }
            }
        }
        if SOFT_FINISH && !returning {
            // A joining soft row's own multiplier stops at its `w1`: there its slack leaves
            // its bound, the row goes beyond its bound, and the walk goes on from the set with
            // it there (without this, a soft row that depends on hard ones at their bounds
            // ended the walk with a ray that proves nothing).
            let now = own * mu.get(j).copied().unwrap_or(0.0);
            let w1 = set.rows.get(j).map_or(Real::INFINITY, |&row| soft_weights(row).0);
            if w1 - now < step {
                set_beyond(beyond, set.rows.get(j), true);
                return Ok((set, None));
            }
        }
        if returning && own * mu.get(j).copied().unwrap_or(0.0) <= step {
            return Ok((set.without(j), None));
        }
        if blocking == j {
            // Rows beyond their bounds are no bounds; whatever they would add, the solver's
            // test of the ray judges. A coefficient of the wrong sign is at rounding level
            // (else its row would have blocked), so it is no part of the dependence: kept,
            // it would pair a row with its other bound, infinite where that is.
            let mut ray = [0.0; NC];
            for p in 0..j {
                let row = set.rows[p];
                let wrong = joined * side(set.upper[p]) * alpha[p] > 0.0;
                if let (false, false, Some(d)) = (is_beyond(beyond, row), wrong, ray.get_mut(row)) {
                    *d = -joined * alpha[p];
                }
            }
            if let Some(d) = set.rows.get(j).and_then(|&row| ray.get_mut(row)) {
                *d = joined;
            }
            return Err(ray);
        }
        for p in 0..j {
            if is_beyond(beyond, set.rows[p]) {
                continue;
            }
            mu[p] -= step * joined * alpha[p];
        }
        if let Some(m) = mu.get_mut(j) {
            *m += joined * step;
        }
        if switch {
            set_beyond(beyond, set.rows.get(blocking), true);
            Ok((set, Some(Path { mu, returning })))
        } else {
            let mu = without_entry(&mu, blocking);
            Ok((set.without(blocking), Some(Path { mu, returning })))
        }
    }

    /// The equality-constrained QP on the rows of `set`: `(U, lambda)` and each multiplier's
    /// sign floor ([`sign_floors`]) into `answer`, or `Err(a)` when its row `a` depends on the
    /// rows before it, `answer` then untouched. With `w = L^-1 q` (`start`, computed once per
    /// attempt), the multipliers solve `(M_A' M_A) lambda = -b_A - M_A' w` and
    /// `U = -L^-T (w + M_A lambda)` (through the eigenbasis `V'` for `L^-1`, `V` for `L^-T`).
    /// With `direct`, where no soft row is beyond its bound, `U` is instead
    /// `-(2H)^-1 q - sum_a lambda_a (2H)^-1 c_a` from the rows' directions
    /// ([`polish_direction`]) and the free answer in `start`, for the sets `direct` says
    /// ([`Directions`]): sums of kept vectors, which vectorise, beside one sweep per attempt
    /// that does not wait for the multipliers, where the sweep back waits on each entry it
    /// solves.
    /// Adds to `spent` the multiply-adds it did, by the model of [`repair_work`]: each sweep
    /// or new column `NV^2 / 2`, each product `NV`, the factor's rows and the substitutions as
    /// counted.
    fn solve_on(
        &mut self,
        set: &Active,
        beyond: &[bool; NC],
        start: &mut Start,
        direct: Directions,
        answer: &mut Answer,
        spent: &mut u64,
    ) -> Result<(), usize> {
        let k = set.len();
        let (n, k64) = (NV as u64, k as u64);
        let sweep = SWEEP_WORK;
        let work = &mut *self.work;
        for a in 0..k {
            let row = set.rows[a];
            // A row that left the set, or went to its end: the rows after it move up one
            // slot, so the factor is updated for its loss rather than built anew from `a`
            // (over every slot held: a primal-dual pass may take several rows out at once).
            if work.rows[a] != row && work.rows.get(a + 1) == Some(&row) {
                work.rotate_out(a, work.held);
                *spent += ((k - a) * (k - a)) as u64;
            }
            if work.rows[a] == row {
                continue;
            }
            // The rows before `a` have their columns in place, so a kept one is later.
            if let Some(b) = (a + 1..work.held.min(MAX_ACTIVE)).find(|&b| work.rows[b] == row) {
                work.swap(a, b);
                continue;
            }
            polish_column(row, &mut work.columns[a]);
            let zeros = work.columns[a]
                .as_flattened()
                .iter()
                .take_while(|&&v| v == 0.0)
                .count();
            work.lead[a] = zeros - zeros % 4;
            *spent += sweep;
            work.rows[a] = row;
            work.held = work.held.max(a + 1);
            work.known = work.known.min(a);
            work.dotted = work.dotted.min(a);
            work.factored = work.factored.min(a);
        }
        let unconstrained = if k == 0 {
            self.free.copied().or_else(|| polish_unconstrained(self.q))
        } else {
            None
        };
        if let Some(u) = unconstrained {
            (answer.u, answer.lambda, answer.floor) = (u, [0.0; MAX_ACTIVE], [0.0; MAX_ACTIVE]);
            answer.direct = false;
            // The answer the rows' directions start from, a sweep saved for a walk from no row.
            start.free = Some(u);
            return Ok(());
        }
        let q = self.q;
        // Where no soft row of the set is beyond its bound, `w` is this attempt's `L^-1 q`,
        // whose products with the columns are kept.
        let plain = !SOFT_FINISH || !set.rows.iter().take(k).any(|&row| is_beyond(beyond, row));
        // A soft row beyond its bound moves `w` away from `L^-1 q`, whose answer `free` is.
        let from_inverse = || set.rows.iter().take(k).all(|r| (..INVERSE_ROWS).contains(r));
        let directions = plain
            && match direct {
                Directions::Off => false,
                Directions::FromInverse => start.free.is_some() || from_inverse(),
                Directions::Every => true,
            };
        // `m_a'w = c_a'(2H)^-1 q = -c_a'U_free`: where the answer is a sum of directions from
        // the problem's free answer, its rows give the products. The sweeps' answer takes
        // them with `w`, which it is exact against.
        let free_rows = directions && self.free.is_some();
        if let (true, None, Some(free)) = (free_rows, &start.rows, self.free) {
            let mut rows = [0.0; NC];
            c_mul(free, &mut rows);
            start.rows = Some(rows);
        }
        // `w`, formed only where the products or the answer need it.
        let mut w = (!free_rows).then(|| start.half(q, spent));
        if let (true, Some(w)) = (SOFT_FINISH, w.as_mut()) {
            // The known force `+-w1 c_i` of each soft row beyond its bound.
            for a in 0..k {
                let row = set.rows[a];
                if is_beyond(beyond, row) {
                    let w1 = soft_weights(row).0;
                    let force = if set.upper[a] { w1 } else { -w1 };
                    let column = work.columns[a].as_flattened();
                    for (t, m) in w.as_flattened_mut().iter_mut().zip(column) {
                        *t += force * *m;
                    }
                }
            }
        }
        for a in work.known..k {
            *spent += (a as u64 + 1) * n;
            let (ma, la) = (work.columns[a].as_flattened(), work.lead[a]);
            for c in 0..a {
                let from = la.max(work.lead[c]);
                let mc = work.columns[c].as_flattened();
                work.gram[c][a] = dot(tail(ma, from), tail(mc, from));
            }
            work.squares[a] = dot(tail(ma, la), tail(ma, la));
        }
        work.known = work.known.max(k);
        // The factor is kept up to the first row whose soft state changed.
        let mut from = work.factored.min(k);
        for a in 0..from {
            if work.beyond[a] != is_beyond(beyond, set.rows[a]) {
                from = a;
                break;
            }
        }
        for a in from..k {
            let out = is_beyond(beyond, set.rows[a]);
            work.beyond[a] = out;
            let w2x2 = if out {
                soft_weights(set.rows[a]).1
            } else {
                0.0
            };
            for c in 0..a {
                // A soft row beyond its bound with no quadratic weight is no row of the
                // system: a unit row, multiplier 0.
                let dropped = work.beyond[c] && soft_weights(set.rows[c]).1 <= 0.0;
                work.gram[a][c] = if (out && w2x2 <= 0.0) || dropped {
                    0.0
                } else {
                    work.gram[c][a]
                };
            }
            // Beyond its bound, a soft row's compliance `1 / (2 w2)` joins its diagonal.
            work.gram[a][a] = if !out {
                work.squares[a]
            } else if w2x2 > 0.0 {
                work.squares[a] + 1.0 / w2x2
            } else {
                1.0
            };
        }
        // Row `i` of the factor: `i^2 / 2` for its entries, `i` for its pivot.
        let f = from as u64;
        *spent += (k64 * k64 * k64 - f * f * f) / 6 + (k64 * k64 - f * f) / 2;
        let factor = factor_rows(&mut work.gram, from, k);
        work.factored = match factor {
            Ok(()) => k,
            Err(j) => j,
        };
        factor?;
        // The bounds the rows are held at, for the sizes of their right-hand sides' terms.
        let mut bound = [0.0; MAX_ACTIVE];
        let lambda = &mut answer.lambda;
        *lambda = [0.0; MAX_ACTIVE];
        // The products with `w` not kept, two substitutions and the floors on `k` rows,
        // applying the answer and the sweep back.
        let kept = match (free_rows, plain) {
            (true, _) => k64,
            (false, true) => work.dotted.min(k) as u64,
            (false, false) => 0,
        };
        *spent += (k64 - kept) * n + 3 * k64 * k64 + n * k64 + sweep;
        for a in 0..k {
            let ma = work.columns[a].as_flattened();
            let row = set.rows[a];
            let at = if set.upper[a] {
                self.hi.get(row)
            } else {
                self.lo.get(row)
            };
            let b = at.copied().unwrap_or(0.0);
            let along = match (&start.rows, &w) {
                (Some(rows), _) if free_rows => -rows.get(row).copied().unwrap_or(0.0),
                _ if plain && a < work.dotted => work.along[a],
                (_, Some(w)) => {
                    let from = work.lead[a];
                    let along = dot(tail(ma, from), tail(w.as_flattened(), from));
                    if plain {
                        work.along[a] = along;
                    }
                    along
                }
                // Not reached: `w` is formed wherever the free answer's rows are not used.
                (_, None) => 0.0,
            };
            lambda[a] = -b - along;
            bound[a] = b;
            if is_beyond(beyond, row) && soft_weights(row).1 <= 0.0 {
                lambda[a] = 0.0;
            }
        }
        if plain && !free_rows {
            work.dotted = k;
        }
        substitute(&work.gram, lambda, k);
        // Row a of the small system in its own scale: the size of its right-hand side's terms,
        // asked for only where a multiplier is past a limit.
        let (columns, lead) = (&work.columns, &work.lead);
        let size = |a: usize| {
            let w = w.get_or_insert_with(|| start.half(q, spent));
            let from = lead[a];
            abs(bound[a])
                + abs_dot(tail(columns[a].as_flattened(), from), tail(w.as_flattened(), from))
        };
        answer.floor = sign_floors(&work.gram, lambda, size, &work.squares, set);
        if directions && start.free.is_none() {
            let w = w.get_or_insert_with(|| start.half(q, spent));
            start.free = Some(swept_free(w));
        }
        answer.direct = match (directions, &start.free) {
            (true, Some(free)) => direct_answer(free, set, lambda, &mut answer.u),
            _ => false,
        };
        if !answer.direct {
            let mut w = match w {
                Some(w) => w,
                None => start.half(q, spent),
            };
            let columns = work.columns.get(..k).unwrap_or(&[]);
            add_columns(w.as_flattened_mut(), columns, lambda.get(..k).unwrap_or(&[]));
            polish_back(&mut w);
            for (v, t) in answer.u.as_flattened_mut().iter_mut().zip(w.as_flattened()) {
                *v = -*t;
            }
        }
        if SOFT_FINISH {
            // The whole multiplier of a soft row beyond its bound: the penalty's slope.
            for a in 0..k {
                let row = set.rows[a];
                if is_beyond(beyond, row) {
                    let w1 = soft_weights(row).0;
                    lambda[a] += if set.upper[a] { w1 } else { -w1 };
                }
            }
        }
        Ok(())
    }
}

/// `U = free - sum_a lambda_a (2H)^-1 c_a` of [`Finisher::solve_on`] into `u`, from the
/// directions of the rows of `set` ([`polish_direction`]) and the free answer `free`; false,
/// `u` untouched, where a row has none. Out of line: inlined, it made the compiled sweep path
/// beside it slower (the AFTI-16's warm solves at N = 10 took 1.08 times as long).
#[inline(never)]
fn direct_answer(
    free: &[[Real; NU]; HORIZON],
    set: &Active,
    lambda: &[Real; MAX_ACTIVE],
    u: &mut [[Real; NU]; HORIZON],
) -> bool {
    let rows = || set.rows.iter().take(set.len());
    if !rows().all(|&row| polish_direction(row).is_some()) {
        return false;
    }
    *u = *free;
    let directions = rows().filter_map(|&row| polish_direction(row));
    let terms = directions.map(|d| d.as_slice()).zip(lambda.iter().map(|&l| -l));
    add_terms(u.as_flattened_mut(), terms);
    true
}

/// `-L^-T w`, the free answer from `w = L^-1 q`: a sweep that does not wait for the
/// multipliers, out of line as [`direct_answer`] is.
#[inline(never)]
fn swept_free(w: &[[Real; NU]; HORIZON]) -> [[Real; NU]; HORIZON] {
    let mut free = *w;
    polish_back(&mut free);
    for v in free.as_flattened_mut() {
        *v = -*v;
    }
    free
}

/// [`add_terms`] over `columns` with the multipliers `lambda`, four columns per pass taken as
/// arrays, which leaves the loop nothing to check but its entries.
#[inline(always)]
fn add_columns(t: &mut [Real], columns: &[[[Real; NU]; HORIZON]], lambda: &[Real]) {
    let (fours, rest) = columns.as_chunks::<4>();
    let (lambdas, rest_lambda) = lambda.as_chunks::<4>();
    for (x, &s) in fours.iter().zip(lambdas) {
        add_four(t, x.each_ref().map(|x| x.as_flattened()), s);
    }
    let rest = rest.iter().map(|x| x.as_flattened());
    add_terms(t, rest.zip(rest_lambda.iter().copied()));
}

/// How far each multiplier of the small system's answer may be of the wrong sign and still
/// count as zero: [`POLISH_TOL`] times the size of the terms of its own row (its right-hand
/// side's, `size`, and its products `S_ac lambda_c`, from the copy of `S` in the upper triangle
/// of `gram`), over its diagonal. Per row, because a floor scaled by the largest multiplier let
/// a wrong-signed one pass on a row that hardly couples to it (a weight of 1e4 on one state hid
/// a multiplier of 1.3e-5 of the wrong sign on an input of another, whose answer was then
/// 2.5e-6 off). A floor is compared only with a multiplier past a limit, of the wrong sign or
/// (a soft row's) above `w1`; every other row's is left 0, which saves `k^2` per repair.
fn sign_floors(
    gram: &[[Real; MAX_ACTIVE]; MAX_ACTIVE],
    lambda: &[Real; MAX_ACTIVE],
    mut size: impl FnMut(usize) -> Real,
    diagonal: &[Real; MAX_ACTIVE],
    set: &Active,
) -> [Real; MAX_ACTIVE] {
    let mut floor = [0.0; MAX_ACTIVE];
    let k = set.len();
    for a in 0..k {
        let signed = -set.wrong_way(a, lambda);
        let past = signed < 0.0 || (SOFT_FINISH && signed > soft_weights(set.rows[a]).0);
        if !past {
            continue;
        }
        let mut terms = size(a) + abs(diagonal[a] * lambda[a]);
        for c in 0..k {
            if c != a {
                let s = if c > a { gram[a][c] } else { gram[c][a] };
                terms += abs(s * lambda[c]);
            }
        }
        floor[a] = POLISH_TOL * terms / diagonal[a];
    }
    floor
}

/// A row joining the set (its last), and where the walk toward its answer has got to.
#[derive(Clone, Copy, Debug)]
struct Path {
    /// The multipliers at the point reached on the way from the answer without the row (all
    /// of the right sign) to the answer with it at its bound.
    mu: [Real; MAX_ACTIVE],
    /// The row is a soft row coming back to its bound from beyond it: its multiplier moves
    /// from the penalty's slope toward zero (the slack's bound `s >= 0` joins), where a
    /// joining hard row's grows from zero.
    returning: bool,
}

/// Where a step toward the answer with a joining row ends.
#[allow(
    clippy::large_enum_variant,
    reason = "the solver allocates nothing: a step's path is returned by value, once per repair"
)]
enum Step {
    /// Nothing stopped it: the answer holds.
    Arrived,
    /// A multiplier reached its limit first, and its row left the set or went beyond its
    /// bound: on from there.
    Stopped(Path),
    /// The returning row's own multiplier reached zero: it is within its bound and left.
    Left,
}

/// The step of a joining row (the last of `set`) from the multipliers on `path`, all of the
/// right sign, toward `lambda`, the answer with the row at its bound: the first multiplier to
/// reach its limit on the way (zero, or a soft row's `w1`) stops it there, its row leaves the
/// set (or goes beyond its bound), and the walk goes on from that point. A multiplier of the
/// wrong sign by less than its `floor` counts as zero.
fn partial_step(
    set: &mut Active,
    path: &Path,
    lambda: &[Real; MAX_ACTIVE],
    floor: &[Real; MAX_ACTIVE],
    beyond: &mut [bool; NC],
) -> Step {
    let (mu, k) = (&path.mu, set.len());
    let (mut step, mut blocking): (Real, usize) = (1.0, k);
    let mut switch = false;
    // A joining hard row's multiplier grows from zero; a returning row's may reach it.
    let limited = if path.returning {
        k
    } else {
        k.saturating_sub(1)
    };
    for a in 0..limited {
        if is_beyond(beyond, set.rows[a]) {
            continue;
        }
        let side = if set.upper[a] { 1.0 } else { -1.0 };
        let (from, to) = (side * mu[a], side * lambda[a]);
        if to < -floor[a] {
            let t = if from > 0.0 { from / (from - to) } else { 0.0 };
            if t < step {
                (step, blocking) = (t, a);
                switch = false;
            }
        }
        if SOFT_FINISH && a + 1 < k {
            let w1 = soft_weights(set.rows[a]).0;
            if to > w1 + floor[a] {
                let t = if from < w1 {
                    (w1 - from) / (to - from)
                } else {
                    0.0
                };
                if t < step {
                    (step, blocking, switch) = (t, a, true);
                }
            }
        }
    }
    if blocking >= k {
        return Step::Arrived;
    }
    if blocking + 1 == k {
        *set = set.without(blocking);
        return Step::Left;
    }
    let mut at = [0.0; MAX_ACTIVE];
    for a in 0..k {
        at[a] = mu[a] + step * (lambda[a] - mu[a]);
    }
    let returning = path.returning;
    if switch {
        set_beyond(beyond, set.rows.get(blocking), true);
        Step::Stopped(Path { mu: at, returning })
    } else {
        *set = set.without(blocking);
        let mu = without_entry(&at, blocking);
        Step::Stopped(Path { mu, returning })
    }
}
