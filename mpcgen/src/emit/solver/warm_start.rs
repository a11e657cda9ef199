//! Where a solve starts: cold (the iterate of `new()`), or warm from the previous solution
//! shifted by one stage.

use proc_macro2::TokenStream;
use quote::quote;

use super::state;
use crate::emit::part::Field;
use crate::emit::plan::Plan;

/// `Solver::cold_start`, `Solver::shift` and `Solver::shifted_rows`.
pub(in crate::emit) fn items(plan: &Plan, fields: &[Field]) -> TokenStream {
    let resets = state::cold_resets(fields);
    // The row blocks after the input rows, each `(first row, rows per stage)`: the state rows,
    // then the rate and the output rows where there are; each shifts by its own stage.
    let mut blocks = vec![(quote!(NV), quote!(NS))];
    if plan.rate_rows {
        blocks.push((quote!(RATE_BASE), quote!(NU)));
    }
    if plan.outputs.is_some() {
        blocks.push((quote!(OUTPUT_BASE), quote!(NE)));
    }
    let shift_rows: TokenStream = blocks
        .iter()
        .enumerate()
        .map(|(b, (first, stride))| {
            let end = blocks.get(b + 1).map(|(next, _)| next);
            quote!(self.y.copy_within(#first + #stride..#end, #first);)
        })
        .collect();
    quote! {
        impl Solver {
            /// The iterate and rho back to their values in [`Solver::new`].
            fn cold_start(&mut self) {
                #resets
            }

            /// Warm start: every stage of `u` and `y` takes the next one's values, the last is
            /// repeated; rho is kept. The rest is in [`Solver::shifted_rows`].
            fn shift(&mut self) {
                self.u.copy_within(1.., 0);
                self.y.copy_within(NU..NV, 0);
                #shift_rows
            }

            /// The rest of a warm start, which the iteration needs and a first exact finish
            /// that passes does not: `z` is not shifted but set to the shifted inputs' rows
            /// clamped to the new bounds (the rows are measured from the free response of x0,
            /// which moved, so a shifted `z` would be off by the response to the applied
            /// input), then `C'z` and `C'y`.
            fn shifted_rows(&mut self) {
                c_mul(&self.u, &mut self.cu);
                for i in 0..NC {
                    self.z[i] = clamp(self.cu[i], self.lo[i], self.hi[i]);
                }
                ct_mul(&self.z, &mut self.ctz);
                ct_mul(&self.y, &mut self.cty);
            }
        }
    }
}
