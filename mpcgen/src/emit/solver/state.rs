//! The `Solver`'s fields as one table: the struct, `new()`, the cold start and the byte count
//! all come from it, so a field cannot be added to one and forgotten in another.

use proc_macro2::TokenStream;
use quote::quote;

use crate::emit::literal;
use crate::emit::part::{Field, Ty};
use crate::emit::plan::Plan;

/// The iterate's fields and the ones the solve keeps from one call to the next; the other parts
/// add theirs (collected in [`super::emit`]).
#[rustfmt::skip]
pub(in crate::emit) fn fields(plan: &Plan) -> Vec<Field> {
    let (problem, lits) = (plan.problem, &plan.lits);
    let field = Field::new;
    let mut fields = vec![
        field("settings", Ty::Settings, "The run-time settings."),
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
    ];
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
        ]);
    }
    fields.push(field("warm", Ty::Flag, "Whether the last solve ended `Solved`, so that a warm start may use it."));
    fields
}

/// The field declarations of `pub struct Solver { ... }`.
pub(in crate::emit) fn declarations(fields: &[Field]) -> TokenStream {
    fields
        .iter()
        .map(|f| {
            let (name, ty, doc) = (f.ident(), f.ty.tokens(), literal::attrs(f.doc));
            quote!(#doc #name: #ty,)
        })
        .collect()
}

/// The body of `new()`: every field at its initial value.
pub(in crate::emit) fn initial_values(fields: &[Field]) -> TokenStream {
    let inits = fields.iter().map(|f| {
        let (name, value) = (f.ident(), f.value());
        quote!(#name: #value,)
    });
    quote!(Self { #(#inits)* })
}

/// The statements of a cold start: the iterate's fields back to their initial values.
pub(in crate::emit) fn cold_resets(fields: &[Field]) -> TokenStream {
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
pub(in crate::emit) fn struct_layout(
    fields: impl Iterator<Item = (usize, usize)>,
) -> (usize, usize) {
    let (size, align) = fields.fold((0, 1), |(size, align), f| (size + f.0, align.max(f.1)));
    (size.next_multiple_of(align), align)
}

/// Bytes of `Solver` with these fields.
pub(in crate::emit) fn bytes<'f>(
    plan: &Plan,
    fields: impl IntoIterator<Item = &'f Field>,
    real: usize,
    settings: (usize, usize),
) -> usize {
    struct_layout(
        fields
            .into_iter()
            .map(|f| f.ty.layout(plan, real, settings)),
    )
    .0
}
