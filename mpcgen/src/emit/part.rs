//! What a part of the solver hands the emitter besides its code: the `Solver` fields it keeps
//! and the tables of numbers it reads. [`super::emit`] collects them from every part; the
//! struct, `new()`, the cold start and the byte count are rendered from the one list of fields
//! (`solver/state.rs`), and the tables go last in the module (`solver/tables.rs`).

use proc_macro2::TokenStream;
use quote::{format_ident, quote};

use super::plan::Plan;

/// The type of a field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Ty {
    /// `[[Real; NU]; HORIZON]`: one value per decision variable, stage by stage.
    Stages,
    /// `[Real; NC]`: one value per constraint row.
    Rows,
    /// `[Real; NX]`.
    State,
    /// `[[Real; NX]; HORIZON]`: one state per stage.
    StateStages,
    /// `[Real; NS]`: one value per kept state.
    Kept,
    /// `[Real; NU]`.
    Input,
    /// `[Real; NV]`: one value per decision variable, flat.
    Variables,
    /// `Real`.
    Real,
    /// The run-time `Settings`.
    Settings,
    /// `usize`.
    Index,
    /// `bool`.
    Flag,
    /// The exact finish's `Workspace`.
    Workspace,
}

impl Ty {
    pub(super) fn tokens(self) -> TokenStream {
        match self {
            Ty::Stages => quote!([[Real; NU]; HORIZON]),
            Ty::Rows => quote!([Real; NC]),
            Ty::State => quote!([Real; NX]),
            Ty::StateStages => quote!([[Real; NX]; HORIZON]),
            Ty::Kept => quote!([Real; NS]),
            Ty::Input => quote!([Real; NU]),
            Ty::Variables => quote!([Real; NV]),
            Ty::Real => quote!(Real),
            Ty::Settings => quote!(Settings),
            Ty::Index => quote!(usize),
            Ty::Flag => quote!(bool),
            Ty::Workspace => quote!(Workspace),
        }
    }

    pub(super) fn default_value(self) -> TokenStream {
        match self {
            Ty::Stages => quote!([[0.0; NU]; HORIZON]),
            Ty::Rows => quote!([0.0; NC]),
            Ty::State => quote!([0.0; NX]),
            Ty::StateStages => quote!([[0.0; NX]; HORIZON]),
            Ty::Kept => quote!([0.0; NS]),
            Ty::Input => quote!([0.0; NU]),
            Ty::Variables => quote!([0.0; NV]),
            Ty::Real => quote!(0.0),
            Ty::Settings => quote!(Settings::DEFAULT),
            Ty::Index => quote!(0),
            Ty::Flag => quote!(false),
            Ty::Workspace => quote!(Workspace::EMPTY),
        }
    }

    /// `(size, alignment)` in bytes on a 64-bit target, with `real` bytes per scalar and
    /// `settings` the layout of `Settings`.
    pub(super) fn layout(
        self,
        plan: &Plan,
        real: usize,
        settings: (usize, usize),
    ) -> (usize, usize) {
        let qp = plan.condensed;
        let active = plan.exact.as_ref().map_or(0, |e| e.max_active);
        match self {
            Ty::Stages => (qp.n_vars * real, real),
            Ty::Rows => (qp.n_rows() * real, real),
            Ty::State => (plan.problem.nx() * real, real),
            Ty::StateStages => (plan.problem.horizon * plan.problem.nx() * real, real),
            Ty::Kept => (qp.kept_states.len() * real, real),
            Ty::Input => (plan.problem.nu() * real, real),
            Ty::Variables => (qp.n_vars * real, real),
            Ty::Real => (real, real),
            Ty::Settings => settings,
            Ty::Index => (8, 8),
            Ty::Flag => (1, 1),
            Ty::Workspace => (
                super::plan::workspace_bytes(qp.n_vars, active, real),
                real.max(8),
            ),
        }
    }
}

/// One variant of `SolveError`: a refused solve or setter.
pub(super) struct Refusal {
    /// The variant.
    pub name: &'static str,
    /// Its doc comment, line by line.
    pub doc: &'static [&'static str],
    /// What `Display` prints.
    pub message: &'static str,
    /// Its return code in the C interface: fixed per variant, so that a code means the same in
    /// every generated header (0 is success, -1 a null or misaligned pointer).
    pub code: i32,
}

/// One field of `Solver`.
pub(super) struct Field {
    pub name: &'static str,
    pub ty: Ty,
    pub doc: &'static str,
    /// Its value in `new()`; `None` is zero.
    pub init: Option<TokenStream>,
    /// Whether a cold start resets it to that value.
    pub cold: bool,
}

impl Field {
    /// A field initialised to zero (or its type's default) and kept by a cold start.
    pub(super) fn new(name: &'static str, ty: Ty, doc: &'static str) -> Self {
        Self {
            name,
            ty,
            doc,
            init: None,
            cold: false,
        }
    }

    /// With `value` in `new()`.
    pub(super) fn init(self, value: TokenStream) -> Self {
        Self {
            init: Some(value),
            ..self
        }
    }

    /// Reset to its initial value by a cold start.
    pub(super) fn cold(self) -> Self {
        Self { cold: true, ..self }
    }

    pub(super) fn ident(&self) -> proc_macro2::Ident {
        format_ident!("{}", self.name)
    }

    pub(super) fn value(&self) -> TokenStream {
        self.init.clone().unwrap_or_else(|| self.ty.default_value())
    }
}

/// A constant table of the generated module.
pub(super) struct Table {
    pub name: &'static str,
    pub doc: &'static str,
    /// Part of the public API.
    pub public: bool,
    /// Its Rust type.
    pub ty: TokenStream,
    /// Its numbers.
    pub values: Values,
    /// Whether they are bounds, which may be infinite.
    pub bounds: bool,
}

/// The numbers of a table.
pub(super) enum Values {
    /// A vector.
    Vector(Vec<f64>),
    /// An array of arrays, emitted as a `static` (large: one copy, not one per use).
    Rows(Vec<Vec<f64>>),
    /// A long vector, emitted as a `static` for the same reason.
    Long(Vec<f64>),
}

impl Table {
    pub(super) fn vector(
        name: &'static str,
        doc: &'static str,
        ty: TokenStream,
        v: Vec<f64>,
    ) -> Self {
        Self {
            name,
            doc,
            public: false,
            ty,
            values: Values::Vector(v),
            bounds: false,
        }
    }

    pub(super) fn bounds(
        name: &'static str,
        doc: &'static str,
        ty: TokenStream,
        v: Vec<f64>,
    ) -> Self {
        Self {
            bounds: true,
            ..Self::vector(name, doc, ty, v)
        }
    }

    /// How many numbers it holds.
    pub fn len(&self) -> usize {
        match &self.values {
            Values::Vector(v) | Values::Long(v) => v.len(),
            Values::Rows(rows) => rows.iter().map(Vec::len).sum(),
        }
    }

    /// `const NAME: TY = [...];`, or `static` for an array of arrays.
    pub(super) fn item(&self, plan: &Plan) -> TokenStream {
        let (name, doc) = (
            format_ident!("{}", self.name),
            super::literal::attrs(self.doc),
        );
        let ty = &self.ty;
        let vis = if self.public { quote!(pub) } else { quote!() };
        match &self.values {
            Values::Vector(v) if self.bounds => {
                let values = plan.lits.bounds(v.iter().copied());
                quote!(#doc #vis const #name: #ty = [#values];)
            }
            Values::Vector(v) => {
                let values = plan.lits.list(v.iter().copied());
                quote!(#doc #vis const #name: #ty = [#values];)
            }
            Values::Long(v) => {
                let values = plan.lits.list(v.iter().copied());
                quote!(#doc #vis static #name: #ty = [#values];)
            }
            Values::Rows(rows) => {
                let rows = rows.iter().map(|r| {
                    let values = plan.lits.list(r.iter().copied());
                    quote!([#values])
                });
                quote!(#doc #vis static #name: #ty = [#(#rows),*];)
            }
        }
    }
}
