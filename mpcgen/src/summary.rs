//! The short report `mpcgen check` prints.

use std::fmt;

use crate::prepare::Prepared;

/// Sizes and numbers a control engineer wants to see before generating code.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Problem name, if any.
    pub name: Option<String>,
    /// Number of states.
    pub nx: usize,
    /// Number of inputs.
    pub nu: usize,
    /// Horizon.
    pub horizon: usize,
    /// Decision variables `nu * N` (`NV`).
    pub n_vars: usize,
    /// Constraint rows kept: inputs plus the finite state rows.
    pub constraint_rows: usize,
    /// Of those, state rows.
    pub state_rows: usize,
    /// Of those, rate rows (`du_min`, `du_max`).
    pub rate_rows: usize,
    /// Of those, output rows (`E`).
    pub output_rows: usize,
    /// The decision variable of the condensed QP.
    pub feedback: crate::validate::Feedback,
    /// How the KKT system is solved.
    pub kkt: crate::validate::Kkt,
    /// Rungs on the ladder (1 under `kkt = "eigen"`).
    pub rungs: usize,
    /// Smallest and largest rung, or the range of the continuous rho.
    pub rho_range: (f64, f64),
    /// The rung the solver starts on.
    pub initial_rho: f64,
    /// What one raise and one lowering of rho really do.
    pub effective_tau: (f64, f64),
    /// Bytes of the KKT tables (factors or basis) in f64.
    pub factor_bytes_f64: usize,
    /// Bytes of the KKT tables in f32.
    pub factor_bytes_f32: usize,
    /// Condition number of H.
    pub h_condition: f64,
    /// Largest relative residual of the KKT tables: over the rungs' factors and the exact
    /// finish's, or of the eigenbasis's two identities.
    pub worst_factor_residual: f64,
    /// What the emitted solver costs, in its configured scalar type.
    pub costs: crate::emit::Costs,
    /// What a user should know before trusting the solver ([`crate::emit::warnings`]).
    pub warnings: Vec<String>,
    /// Whether the file asks for the exact finish (`solver.polish`).
    pub polish_requested: bool,
    /// What the problem adds to the plain MPC problem (soft bounds, an affine term), one
    /// `(label, text)` per line; empty for a plain problem.
    pub extensions: Vec<(&'static str, String)>,
}

impl Summary {
    /// Summarises a prepared problem.
    pub fn of(p: &Prepared) -> Self {
        let (problem, qp, ladder) = (&p.problem, &p.condensed, &p.ladder);
        let costs = crate::emit::costs(p);
        Self {
            name: problem.name.clone(),
            nx: problem.nx(),
            nu: problem.nu(),
            horizon: problem.horizon,
            n_vars: qp.n_vars,
            constraint_rows: qp.n_rows(),
            state_rows: qp.state_rows(),
            rate_rows: qp.rate_rows,
            output_rows: qp.output_rows,
            feedback: problem.settings.feedback,
            kkt: problem.settings.kkt,
            rungs: ladder.len(),
            // Validation sets the continuous rho's range in the settings.
            rho_range: match problem.settings.kkt {
                crate::validate::Kkt::Ladder => (ladder.rhos[0], ladder.rhos[ladder.len() - 1]),
                crate::validate::Kkt::Eigen => (problem.settings.rho_min, problem.settings.rho_max),
            },
            initial_rho: ladder.rhos[ladder.initial],
            effective_tau: (ladder.effective_tau_incr(), ladder.effective_tau_decr()),
            factor_bytes_f64: ladder.numbers(qp.n_vars) * 8,
            factor_bytes_f32: ladder.numbers(qp.n_vars) * 4,
            h_condition: qp.h_condition,
            worst_factor_residual: ladder.worst_residual(),
            costs,
            warnings: crate::emit::warnings(p),
            polish_requested: problem.settings.polish,
            extensions: extensions(p, &costs),
        }
    }
}

/// The lines of [`Summary::extensions`].
fn extensions(p: &Prepared, costs: &crate::emit::Costs) -> Vec<(&'static str, String)> {
    let (problem, qp) = (&p.problem, &p.condensed);
    let mut out = Vec::new();
    if let Some(c) = &problem.c {
        let c: Vec<String> = c.iter().map(|x| format!("{x}")).collect();
        out.push((
            "affine term",
            format!(
                "c = [{}] in x+ = A x + B u + c (set_affine_term changes it at run time)",
                c.join(", ")
            ),
        ));
    }
    let runtime = problem.runtime;
    let names = [
        (runtime.trajectories, "reference trajectories"),
        (runtime.bounds, "bounds"),
        (runtime.predicted_states, "predicted states"),
    ];
    let data: Vec<&str> = names.iter().filter(|n| n.0).map(|n| n.1).collect();
    if !data.is_empty() {
        let mut plain = p.clone();
        plain.problem.runtime = crate::validate::Runtime::default();
        let extra = costs.solver_bytes - crate::emit::costs(&plain).solver_bytes;
        out.push((
            "run-time data",
            format!("{}: {extra} bytes per Solver", data.join(", ")),
        ));
    }
    if problem.previous_input() {
        let mut what = Vec::new();
        if problem.rate_rows() {
            what.push(format!(
                "du_min/du_max on u_k - u_(k-1): {} rows after the state rows",
                qp.rate_rows
            ));
        }
        if problem.r_delta.is_some() {
            what.push("R_delta weighs them in the cost (H and q)".to_owned());
        }
        out.push((
            "input rates",
            format!(
                "{}; u_(-1) is the last solve's first input, or set_previous_input",
                what.join("; ")
            ),
        ));
    }
    if let Some((e, _, _)) = &problem.outputs {
        out.push((
            "output rows",
            format!(
                "e_min <= E x_k <= e_max, {} per stage: {} rows after the rate rows",
                e.nrows(),
                qp.output_rows
            ),
        ));
    }
    if !problem.output_soft.is_empty() {
        let soft: Vec<String> = (0..problem.output_soft.len())
            .filter_map(|r| {
                problem.output_soft[r].map(|(w1, w2)| format!("{r} (w1 = {w1}, w2 = {w2})"))
            })
            .collect();
        out.push((
            "soft outputs",
            format!(
                "rows of E {}: a violation e costs w1 |e| + w2 e^2, at every stage",
                soft.join(", ")
            ),
        ));
    }
    if !problem.soft.is_empty() {
        let soft: Vec<String> = (0..problem.nx())
            .filter_map(|i| problem.soft[i].map(|(w1, w2)| format!("{i} (w1 = {w1}, w2 = {w2})")))
            .collect();
        let per_stage = problem.soft.iter().flatten().count();
        out.push((
            "soft bounds",
            format!(
                "states {}: {} of the {} state rows; no extra variables, {} bytes of weight tables",
                soft.join(", "),
                per_stage * problem.horizon,
                qp.state_rows(),
                2 * qp.kept_states.len() * p.problem.settings.scalar_bytes()
            ),
        ));
    }
    out
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(name) = &self.name {
            writeln!(f, "problem           {name}")?;
        }
        writeln!(f, "states (nx)       {}", self.nx)?;
        writeln!(f, "inputs (nu)       {}", self.nu)?;
        writeln!(f, "horizon (N)       {}", self.horizon)?;
        writeln!(f, "variables         {}", self.n_vars)?;
        let mut more = String::new();
        for (rows, what) in [(self.rate_rows, "rate"), (self.output_rows, "output")] {
            if rows > 0 {
                more += &format!(" + {rows} {what} rows");
            }
        }
        writeln!(
            f,
            "constraint rows   {} ({} input rows + {} state rows{more})",
            self.constraint_rows, self.n_vars, self.state_rows
        )?;
        writeln!(
            f,
            "decision variable {}",
            match self.feedback {
                crate::validate::Feedback::None => "the inputs u_k",
                crate::validate::Feedback::Lqr =>
                    "v_k in u_k = u_ref - K (x_k - x_ref) + v_k, K the LQR gain (feedback = \"lqr\")",
            }
        )?;
        for (label, text) in &self.extensions {
            writeln!(f, "{label:<17} {text}")?;
        }
        let (lo, hi) = (short(self.rho_range.0), short(self.rho_range.1));
        match self.kkt {
            crate::validate::Kkt::Ladder => writeln!(
                f,
                "ladder            {} rungs, rho {lo} .. {hi}, starts at rho = {}",
                self.rungs, self.initial_rho
            )?,
            crate::validate::Kkt::Eigen => writeln!(
                f,
                "eigenbasis        one table for every rho, rho continuous in {lo} .. {hi}, \
                 starts at rho = {}",
                self.initial_rho
            )?,
        }
        writeln!(
            f,
            "effective tau     incr {:.4}, decr {:.4}",
            self.effective_tau.0, self.effective_tau.1
        )?;
        writeln!(
            f,
            "{}     {} bytes as f64, {} bytes as f32",
            match self.kkt {
                crate::validate::Kkt::Ladder => "factor tables",
                crate::validate::Kkt::Eigen => "basis tables ",
            },
            self.factor_bytes_f64,
            self.factor_bytes_f32
        )?;
        writeln!(
            f,
            "generated solver  {} bytes of tables, {} bytes per Solver, ~{} multiply-adds per iteration",
            self.costs.table_bytes, self.costs.solver_bytes, self.costs.iteration_macs
        )?;
        for b in &self.costs.backends {
            writeln!(
                f,
                "kkt = {:<11} {} bytes of tables, {} bytes per Solver, ~{} multiply-adds per \
                 iteration{}",
                format!("\"{}\"", b.name),
                b.table_bytes,
                b.solver_bytes,
                b.iteration_macs,
                if b.chosen { " (this solver)" } else { "" }
            )?;
        }
        match &self.costs.polish {
            Some(p) if self.kkt == crate::validate::Kkt::Eigen => writeln!(
                f,
                "exact finish      on, through the eigenbasis: the rows' scales {} bytes, workspace \
                 {} bytes (up to {} active rows), ~{} multiply-adds per attempt + {} per active row",
                p.table_bytes, p.workspace_bytes, p.max_active, p.base_macs, p.row_macs
            )?,
            Some(p) => writeln!(
                f,
                "exact finish      on: {} {} bytes, workspace {} bytes (up to {} active rows), \
                 ~{} multiply-adds per attempt + {} per active row",
                p.tables(),
                p.table_bytes,
                p.workspace_bytes,
                p.max_active,
                p.base_macs,
                p.row_macs
            )?,
            None if self.polish_requested => writeln!(
                f,
                "exact finish      off: its answers would not be exact in this scalar type (warning below)"
            )?,
            None => writeln!(f, "exact finish      off (solver.polish = false)")?,
        }
        writeln!(f, "cond(H)           {:.3e}", self.h_condition)?;
        write!(f, "worst factor res. {:.1e}", self.worst_factor_residual)?;
        for w in &self.warnings {
            write!(f, "\nwarning           {w}")?;
        }
        Ok(())
    }
}

/// A rung to four significant digits: `1.508e-3`, `7e2`.
fn short(x: f64) -> String {
    let text = format!("{x:.3e}");
    let (mantissa, exponent) = text.split_once('e').unwrap_or((&text, "0"));
    let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
    format!("{mantissa}e{exponent}")
}
