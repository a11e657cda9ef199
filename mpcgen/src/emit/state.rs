//! The `Solver`'s fields as one table: the struct, `new()`, the cold start and the byte count
//! all come from it, so a field cannot be added to one and forgotten in another.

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
    fn tokens(self) -> TokenStream {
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

    fn default_value(self) -> TokenStream {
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
    fn layout(self, plan: &Plan, real: usize, settings: (usize, usize)) -> (usize, usize) {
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
                super::polish::workspace_bytes(qp.n_vars, active, real),
                real.max(8),
            ),
        }
    }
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

/// The fields of this variant, in declaration order.
#[rustfmt::skip]
pub(super) fn fields(plan: &Plan) -> Vec<Field> {
    let (problem, lits) = (plan.problem, &plan.lits);
    let field = Field::new;
    let mut fields = vec![field("settings", Ty::Settings, "The run-time settings.")];
    fields.extend(super::data::reference_fields(plan));
    fields.extend([
        field("u", Ty::Stages, "The decision variable `U` (or `V` with feedback).").cold(),
        field("out", Ty::Stages, "The last solve's inputs within their bounds: what `inputs` returns."),
        field("ut", Ty::Stages, "`U~`, the KKT solution of the iteration (its right-hand side before)."),
        field("q", Ty::Stages, "The linear cost term `q` of this solve's QP."),
        field("ctz", Ty::Stages, "`C' z`, kept for the next right-hand side and the dual residual.").cold(),
        field("cty", Ty::Stages, "`C' y`, kept for the next right-hand side and the dual tolerance.").cold(),
        field("z", Ty::Rows, "The split variable `z`, in the box `[lo, hi]`.").cold(),
        field("y", Ty::Rows, "The unscaled dual `y`.").cold(),
        field("cu", Ty::Rows, "`C U` of the (relaxed) iterate.").cold(),
        field("zt", Ty::Rows, "`z~ = C U~`."),
        field("lo", Ty::Rows, "Lower bounds of the rows for this solve's x0.").init(quote!(LO_INIT)),
        field("hi", Ty::Rows, "Upper bounds of the rows for this solve's x0.").init(quote!(HI_INIT)),
    ]);
    if let Some(c) = &problem.c {
        let c = lits.list(c.iter().copied());
        fields.push(field("c", Ty::State, "The affine term `c` of the dynamics, kept up to date by `set_affine_term`.").init(quote!([#c])));
    }
    if plan.previous_input() {
        fields.push(field("u_prev", Ty::Input, "The previous input `u_(-1)` of the rates: the last solve's first input, unless `set_previous_input` set it since."));
    }
    if plan.gain.is_some() {
        fields.extend([
            field("offset", Ty::Rows, "`C U_free`: the open-loop rows of the free input, by which this form's rows differ from those of the QP in the inputs."),
            super::data::feedforward_field(plan),
        ]);
    }
    fields.extend(super::polish::fields(plan));
    fields.extend(super::penalty::fields(plan.kkt == super::plan::Kkt::Eigen));
    fields.extend(super::data::other_fields(plan));
    fields.extend([
        field("warm", Ty::Flag, "Whether the last solve ended `Solved`, so that a warm start may use it."),
    ]);
    fields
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

    fn ident(&self) -> proc_macro2::Ident {
        format_ident!("{}", self.name)
    }

    fn value(&self) -> TokenStream {
        self.init.clone().unwrap_or_else(|| self.ty.default_value())
    }
}

/// The field declarations of `pub struct Solver { ... }`.
pub(super) fn declarations(fields: &[Field]) -> TokenStream {
    fields
        .iter()
        .map(|f| {
            let (name, ty, doc) = (f.ident(), f.ty.tokens(), super::literal::attrs(f.doc));
            quote!(#doc #name: #ty,)
        })
        .collect()
}

/// The body of `new()`: every field at its initial value.
pub(super) fn initial_values(fields: &[Field]) -> TokenStream {
    let inits = fields.iter().map(|f| {
        let (name, value) = (f.ident(), f.value());
        quote!(#name: #value,)
    });
    quote!(Self { #(#inits)* })
}

/// The statements of a cold start: the iterate's fields back to their initial values.
pub(super) fn cold_resets(fields: &[Field]) -> TokenStream {
    fields
        .iter()
        .filter(|f| f.cold)
        .map(|f| {
            let (name, value) = (f.ident(), f.value());
            quote!(self.#name = #value;)
        })
        .collect()
}

/// `(size, alignment)` of a struct with fields of these layouts: rustc orders the fields by
/// alignment, so only the tail is padded.
pub(super) fn struct_layout(fields: impl Iterator<Item = (usize, usize)>) -> (usize, usize) {
    let (size, align) = fields.fold((0, 1), |(size, align), f| (size + f.0, align.max(f.1)));
    (size.next_multiple_of(align), align)
}

/// Bytes of `Solver` with these fields.
pub(super) fn bytes(plan: &Plan, fields: &[Field], real: usize, settings: (usize, usize)) -> usize {
    struct_layout(fields.iter().map(|f| f.ty.layout(plan, real, settings))).0
}
