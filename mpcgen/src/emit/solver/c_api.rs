//! The C interface of `[c_api] prefix = "..."`: one `extern "C"` function per method of the
//! Rust API, each named `PREFIX_method`, over the same `Solver`. The list of functions below is
//! what both the Rust wrappers and the C header (`emit/report/header.rs`) are written from.
//!
//! The wrappers check every pointer (null or misaligned is `-1`, and nothing happens), copy
//! what they read before they write, and return the code of the Rust API's `SolveError`
//! otherwise; they cannot panic (the no-panic proof covers them), so nothing unwinds into C.

use proc_macro2::TokenStream;
use quote::{format_ident, quote};

use super::api::{SettingTy, refusals, settings_table};
use crate::emit::literal;
use crate::emit::part::Field;
use crate::emit::plan::Plan;

/// The code of success.
pub(in crate::emit) const OK: i32 = 0;
/// The code of a null or misaligned pointer.
pub(in crate::emit) const NULL_POINTER: i32 = -1;
/// The alignment C gives a solver's memory (a union with a `double`, a `uint64_t` and a
/// pointer), which the Rust type must not exceed.
pub(in crate::emit) const SOLVER_ALIGN: usize = 8;

/// `(variant, what it means)` of `Status`, in the order of their C codes 0, 1, ...
pub(in crate::emit) const STATUSES: [(&str, &str); 4] = [
    (
        "Solved",
        "the plan meets the promise of the solver's documentation",
    ),
    (
        "MaxIterations",
        "the iteration limit came first; the last iterate is kept",
    ),
    (
        "PrimalInfeasible",
        "no input sequence meets the bounds from this state",
    ),
    (
        "NonFinite",
        "a NaN or an infinity appeared; the inputs are the input reference, clamped",
    ),
];

/// `(variant, what it means)` of `Finish`, in the order of their C codes 0, 1, ...
pub(in crate::emit) const FINISHES: [(&str, &str); 8] = [
    ("Polished", "the exact finish answered"),
    (
        "LeftOut",
        "the solver was generated without the exact finish",
    ),
    ("Off", "the polish setting is off"),
    ("NotTried", "no attempt was due: the solve ended first"),
    (
        "NoRoom",
        "the active set had more rows than the finish has room for",
    ),
    ("Budget", "the finish's repairs or work ran out"),
    ("Refused", "no active set passed the finish's check"),
    ("Infeasible", "the finish proved the QP infeasible"),
];

/// A C scalar type of the interface's structs.
#[derive(Clone, Copy)]
pub(in crate::emit) enum Scalar {
    /// `int32_t`.
    I32,
    /// `uint32_t`.
    U32,
    /// `uint64_t`.
    U64,
    /// The solver's scalar, `PREFIX_real`.
    Real,
    /// `bool`.
    Bool,
}

impl Scalar {
    fn rust(self) -> TokenStream {
        match self {
            Scalar::I32 => quote!(i32),
            Scalar::U32 => quote!(u32),
            Scalar::U64 => quote!(u64),
            Scalar::Real => quote!(Real),
            Scalar::Bool => quote!(bool),
        }
    }

    /// The C type, with `prefix` that of `PREFIX_real`.
    pub(in crate::emit) fn c(self, prefix: &str) -> String {
        match self {
            Scalar::I32 => "int32_t".into(),
            Scalar::U32 => "uint32_t".into(),
            Scalar::U64 => "uint64_t".into(),
            Scalar::Real => format!("{prefix}_real"),
            Scalar::Bool => "bool".into(),
        }
    }
}

/// `(field, type, doc)` of `PREFIX_info`, in its order: the fields of `Info`, `status` and
/// `finish` as their codes.
pub(in crate::emit) const INFO: [(&str, Scalar, &str); 9] = [
    ("status", Scalar::I32, "How the solve ended: a STATUS code."),
    (
        "finish",
        Scalar::I32,
        "What became of the exact finish: a FINISH code.",
    ),
    ("iterations", Scalar::U32, "ADMM iterations run."),
    (
        "repairs",
        Scalar::U32,
        "Repairs the exact finish made to its guesses.",
    ),
    ("rho", Scalar::Real, "The penalty in use at the end."),
    (
        "primal_residual",
        Scalar::Real,
        "Final ||C U - z|| (of the polished answer where polished).",
    ),
    (
        "dual_residual",
        Scalar::Real,
        "Final ||rho C'(z - z_prev)||; 0 when polished.",
    ),
    (
        "finish_work",
        Scalar::U64,
        "Multiply-adds the exact finish spent, by its cost model.",
    ),
    (
        "polished",
        Scalar::Bool,
        "Whether the answer is the exact finish's.",
    ),
];

/// The C type of a setting.
pub(in crate::emit) fn setting_scalar(ty: SettingTy) -> Scalar {
    match ty {
        SettingTy::Real => Scalar::Real,
        SettingTy::Count => Scalar::U32,
        SettingTy::Flag => Scalar::Bool,
    }
}

/// The length of an array parameter.
#[derive(Clone, Copy)]
pub(in crate::emit) enum Len {
    /// `NX`.
    State,
    /// `NU`.
    Input,
    /// `NC`.
    Rows,
    /// `HORIZON * NU`, stage by stage.
    Inputs,
    /// `HORIZON * NX`, stage by stage.
    States,
}

impl Len {
    fn rust(self) -> TokenStream {
        match self {
            Len::State => quote!([Real; NX]),
            Len::Input => quote!([Real; NU]),
            Len::Rows => quote!([Real; NC]),
            Len::Inputs => quote!([[Real; NU]; HORIZON]),
            Len::States => quote!([[Real; NX]; HORIZON]),
        }
    }

    /// The length in the header, with `upper` the prefix in capitals.
    pub(in crate::emit) fn c(self, upper: &str) -> String {
        match self {
            Len::State => format!("{upper}_NX"),
            Len::Input => format!("{upper}_NU"),
            Len::Rows => format!("{upper}_NC"),
            Len::Inputs => format!("{upper}_HORIZON * {upper}_NU"),
            Len::States => format!("{upper}_HORIZON * {upper}_NX"),
        }
    }
}

/// A parameter of a C function.
#[derive(Clone, Copy)]
pub(in crate::emit) enum Param {
    /// The solver's memory before `init`: written, never read.
    Memory,
    /// The solver, changed.
    SolverMut,
    /// The solver, read.
    Solver,
    /// An array of scalars the function reads.
    In(&'static str, Len),
    /// An array of scalars the function writes.
    Out(&'static str, Len),
    /// The info of a solve, written unless it is NULL.
    InfoOut,
    /// Settings the function reads.
    SettingsIn,
    /// Settings the function writes.
    SettingsOut,
}

impl Param {
    /// The parameter's name, in C and in Rust.
    pub(in crate::emit) fn name(self) -> &'static str {
        match self {
            Param::Memory | Param::SolverMut | Param::Solver => "solver",
            Param::In(name, _) | Param::Out(name, _) => name,
            Param::InfoOut => "info",
            Param::SettingsIn | Param::SettingsOut => "settings",
        }
    }

    /// The type of the Rust wrapper's argument.
    fn rust_type(self) -> TokenStream {
        match self {
            Param::Memory | Param::SolverMut => quote!(*mut Solver),
            Param::Solver => quote!(*const Solver),
            Param::In(..) => quote!(*const Real),
            Param::Out(..) => quote!(*mut Real),
            Param::InfoOut => quote!(*mut CInfo),
            Param::SettingsIn => quote!(*const CSettings),
            Param::SettingsOut => quote!(*mut CSettings),
        }
    }

    /// The statement that binds the argument for the body: a reference or a copy, or an early
    /// return of [`NULL_POINTER`].
    fn bind(self) -> TokenStream {
        let name = format_ident!("{}", self.name());
        match self {
            // Before `init` the memory holds no `Solver`: no reference to it may be made.
            Param::Memory => quote! {
                if #name.is_null() || !#name.is_aligned() {
                    return #NULL_POINTER;
                }
            },
            Param::SolverMut | Param::Out(..) | Param::SettingsOut => {
                let cast = match self {
                    Param::Out(_, len) => {
                        let ty = len.rust();
                        quote!(.cast::<#ty>())
                    }
                    _ => quote!(),
                };
                quote! {
                    // SAFETY: the header's contract: a non-null, aligned pointer points to
                    // what its type says, which no other argument overlaps.
                    let Some(#name) = (unsafe { exclusive(#name #cast) }) else {
                        return #NULL_POINTER;
                    };
                }
            }
            Param::Solver => quote! {
                // SAFETY: as above.
                let Some(#name) = (unsafe { shared(#name) }) else {
                    return #NULL_POINTER;
                };
            },
            Param::In(_, len) => {
                let ty = len.rust();
                quote! {
                    // SAFETY: as above; the numbers are copied, so the array may be one the
                    // function writes.
                    let Some(#name) = (unsafe { read(#name.cast::<#ty>()) }) else {
                        return #NULL_POINTER;
                    };
                }
            }
            Param::SettingsIn => quote! {
                // SAFETY: as above.
                let Some(#name) = (unsafe { read(#name) }) else {
                    return #NULL_POINTER;
                };
            },
            // NULL asks for no info; a misaligned pointer is refused before the solve.
            Param::InfoOut => quote! {
                if !#name.is_aligned() {
                    return #NULL_POINTER;
                }
                // SAFETY: as above.
                let #name = unsafe { #name.as_mut() };
            },
        }
    }
}

/// One function of the C interface.
pub(in crate::emit) struct Function {
    /// The name after the prefix.
    pub name: &'static str,
    /// What it does, for the header and the Rust docs.
    pub doc: String,
    /// Its parameters, in order.
    pub params: Vec<Param>,
    /// The Rust statements after the parameters are bound; they end in the return code.
    body: TokenStream,
}

fn function(name: &'static str, doc: &str, params: &[Param], body: TokenStream) -> Function {
    Function {
        name,
        doc: doc.to_owned(),
        params: params.to_vec(),
        body,
    }
}

/// Every function of the C interface of this problem, in the header's order.
pub(in crate::emit) fn functions(plan: &Plan, fields: &[Field]) -> Vec<Function> {
    let mut all = solver_functions(fields);
    all.extend(feature_functions(plan));
    all.extend(settings_and_model());
    all
}

/// `init`, `solve`, the getters of the solution and the setters of the references.
fn solver_functions(fields: &[Field]) -> Vec<Function> {
    use Len::*;
    use Param::*;
    let writes = fields.iter().map(|f| {
        let (name, value) = (f.ident(), f.value());
        // SAFETY: `solver` is non-null and aligned (checked above) and points to memory for
        // a `Solver`; each field is written once, in place, without reading the old bytes.
        quote!(unsafe { (&raw mut (*solver).#name).write(#value) };)
    });
    vec![
        function(
            "init",
            "Makes the memory at `solver` a solver with the problem file's settings and \
             references and a cold start. Call it once before any other function on that \
             memory; calling it again resets the solver.",
            &[Memory],
            // Field by field, so that a solver of many kilobytes is never built on the stack
            // first, nor copied from a constant image of itself in flash.
            quote!(#(#writes)* #OK),
        ),
        function(
            "solve",
            "Solves the MPC problem from the state `x0` and, unless `info` is NULL, writes what \
             the solve did there. Returns 0 when the solve ran (its status is in `info`), or the \
             error code of a refusal, which changes nothing: a state or a reference that is not \
             finite, settings out of range, or run-time data that is not finite.",
            &[SolverMut, In("x0", State), InfoOut],
            quote! {
                match solver.solve(&x0) {
                    Ok(i) => {
                        if let Some(info) = info {
                            *info = CInfo::of(&i);
                        }
                        #OK
                    }
                    Err(e) => code(e),
                }
            },
        ),
        function(
            "first_input",
            "Writes the first input of the last solution, the one to apply now, within the input \
             bounds.",
            &[Solver, Out("u", Input)],
            quote!(*u = solver.first_input(); #OK),
        ),
        function(
            "inputs",
            "Writes the whole input sequence of the last solution, stage by stage, within the \
             input bounds.",
            &[Solver, Out("u", Inputs)],
            quote!(*u = *solver.inputs(); #OK),
        ),
        function(
            "constraint_duals",
            "Writes the multipliers of the constraint rows of the last solution (the rows of \
             the condensed QP: the inputs, then the kept state rows).",
            &[Solver, Out("y", Rows)],
            quote!(*y = *solver.constraint_duals(); #OK),
        ),
        function(
            "set_state_reference",
            "Changes the state reference for the following solves (the same at every stage). \
             One that is not finite makes the next solve return the reference error.",
            &[SolverMut, In("x_ref", State)],
            quote!(solver.set_state_reference(&x_ref); #OK),
        ),
        function(
            "set_input_reference",
            "Changes the input reference for the following solves (the same at every stage). \
             One that is not finite makes the next solve return the reference error.",
            &[SolverMut, In("u_ref", Input)],
            quote!(solver.set_input_reference(&u_ref); #OK),
        ),
    ]
}

/// The setters and getters of `[runtime]`, the rates and the affine term, where the problem has
/// them.
fn feature_functions(plan: &Plan) -> Vec<Function> {
    use Len::*;
    use Param::*;
    let mut all = Vec::new();
    let runtime = plan.problem.runtime;
    if runtime.trajectories {
        all.push(function(
            "set_state_reference_trajectory",
            "Changes the state reference of x_1 .. x_N for the following solves: entry k (of \
             NX numbers) is that of x_(k+1).",
            &[SolverMut, In("x_ref", States)],
            quote!(solver.set_state_reference_trajectory(&x_ref); #OK),
        ));
        all.push(function(
            "set_input_reference_trajectory",
            "Changes the input reference of u_0 .. u_(N-1) for the following solves.",
            &[SolverMut, In("u_ref", Inputs)],
            quote!(solver.set_input_reference_trajectory(&u_ref); #OK),
        ));
    }
    if runtime.bounds {
        all.push(function(
            "set_input_bounds",
            "Changes the input bounds for the following solves (infinite entries allowed). \
             Refused, changing nothing, with the bounds error for a NaN, lo > hi, a lower bound \
             of +inf or an upper one of -inf.",
            &[SolverMut, In("lo", Input), In("hi", Input)],
            quote! {
                match solver.set_input_bounds(&lo, &hi) {
                    Ok(()) => #OK,
                    Err(e) => code(e),
                }
            },
        ));
        all.push(function(
            "set_state_bounds",
            "Changes the state bounds of x_1 .. x_N for the following solves (infinite entries \
             allowed). Refused, changing nothing, as the input bounds are, and with the no-row \
             error for a finite bound on a state whose bounds in the problem file are infinite \
             on both sides.",
            &[SolverMut, In("lo", State), In("hi", State)],
            quote! {
                match solver.set_state_bounds(&lo, &hi) {
                    Ok(()) => #OK,
                    Err(e) => code(e),
                }
            },
        ));
    }
    if runtime.predicted_states {
        all.push(function(
            "predicted_states",
            "Writes the states x_1 .. x_N that the last solution's inputs lead to from the last \
             solve's x0, by the model; zero before the first solve.",
            &[Solver, Out("x", States)],
            quote!(*x = solver.predicted_states(); #OK),
        ));
    }
    if plan.previous_input() {
        all.push(function(
            "set_previous_input",
            "Sets the previous input u_(-1), from which the next solve measures the first rate \
             u_0 - u_(-1): the input the actuator really holds. Without a call it is the last \
             solve's first input (0 before the first solve).",
            &[SolverMut, In("u", Input)],
            quote!(solver.set_previous_input(&u); #OK),
        ));
    }
    if plan.affine {
        all.push(function(
            "set_affine_term",
            "Changes the affine term c of the dynamics x+ = A x + B u + c for the following \
             solves.",
            &[SolverMut, In("c", State)],
            quote!(solver.set_affine_term(&c); #OK),
        ));
    }
    all
}

/// The settings' getter and setter, and the model's step.
fn settings_and_model() -> Vec<Function> {
    use Len::*;
    use Param::*;
    vec![
        function(
            "get_settings",
            "Writes the solver's run-time settings.",
            &[Solver, SettingsOut],
            quote!(*settings = CSettings::of(&solver.settings); #OK),
        ),
        function(
            "set_settings",
            "Changes the run-time settings. Refused, changing nothing, with the settings error \
         where a tolerance is not positive and finite or max_iter is 0.",
            &[SolverMut, SettingsIn],
            quote! {
                let settings = settings.rust();
                if !settings.is_valid() {
                    return code(SolveError::InvalidSettings);
                }
                solver.settings = settings;
                #OK
            },
        ),
        function(
            "predict",
            "Writes the model's next state from x and u (x_next may be x).",
            &[In("x", State), In("u", Input), Out("x_next", State)],
            quote!(*x_next = predict(&x, &u); #OK),
        ),
    ]
}

/// The `extern "C"` function of `f`: its parameters checked and bound, then its body.
fn wrapper(prefix: &str, f: Function) -> TokenStream {
    let symbol = format_ident!("{prefix}_{}", f.name);
    let doc = format!(
        " `{prefix}_{}` in the C header: {}\n\n # Safety\n\n Each pointer is NULL, or aligned \
         and pointing to what the header says (an initialised solver but for `{prefix}_init`), \
         and no array overlaps the solver; NULL or a misaligned pointer returns -1 and changes \
         nothing.",
        f.name, f.doc
    );
    let params = f.params.iter().map(|p| {
        let (name, ty) = (format_ident!("{}", p.name()), p.rust_type());
        quote!(#name: #ty)
    });
    let binds = f.params.iter().map(|p| p.bind());
    let body = f.body;
    quote! {
        #[doc = #doc]
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn #symbol(#(#params),*) -> i32 {
            #(#binds)*
            #body
        }
    }
}

/// `CInfo` and `CSettings`, the structs C sees, and their conversions.
fn structs(plan: &Plan) -> TokenStream {
    let settings = settings_table(plan);
    let setting_fields = settings.iter().map(|(name, ty, doc, _)| {
        let (name, ty, doc) = (format_ident!("{name}"), ty.tokens(), literal::attrs(doc));
        quote!(#doc pub #name: #ty,)
    });
    let setting_names: Vec<_> = settings
        .iter()
        .map(|(name, ..)| format_ident!("{name}"))
        .collect();
    let info_fields = INFO.iter().map(|(name, ty, doc)| {
        let (name, ty, doc) = (format_ident!("{name}"), ty.rust(), literal::attrs(doc));
        quote!(#doc pub #name: #ty,)
    });
    let arms = |ty: TokenStream, names: &[(&str, &str)]| -> Vec<TokenStream> {
        names
            .iter()
            .zip(0i32..)
            .map(|((name, _), code)| {
                let name = format_ident!("{name}");
                quote!(#ty::#name => #code,)
            })
            .collect()
    };
    let (statuses, finishes) = (
        arms(quote!(Status), &STATUSES),
        arms(quote!(Finish), &FINISHES),
    );
    let info_values = INFO.iter().map(|(name, ..)| {
        let field = format_ident!("{name}");
        match *name {
            "status" => quote!(status: match i.status { #(#statuses)* },),
            "finish" => quote!(finish: match i.finish { #(#finishes)* },),
            _ => quote!(#field: i.#field,),
        }
    });
    quote! {
        /// `PREFIX_info`: what a solve did, as [`Info`] says.
        #[repr(C)]
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct CInfo {
            #(#info_fields)*
        }

        impl CInfo {
            fn of(i: &Info) -> Self {
                Self { #(#info_values)* }
            }
        }

        /// `PREFIX_settings`: the run-time settings (see [`Settings`]).
        #[repr(C)]
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct CSettings {
            #(#setting_fields)*
        }

        impl CSettings {
            fn of(s: &Settings) -> Self {
                Self { #(#setting_names: s.#setting_names,)* }
            }

            fn rust(&self) -> Settings {
                Settings { #(#setting_names: self.#setting_names,)* }
            }
        }
    }
}

/// The checks every wrapper makes of its pointers before it reads or writes through them.
fn pointers() -> TokenStream {
    quote! {
        /// `p` as a shared reference: `None` where it is null or misaligned.
        ///
        /// # Safety
        ///
        /// Where it is neither, `p` points to a valid `T` that nothing changes meanwhile.
        unsafe fn shared<'a, T>(p: *const T) -> Option<&'a T> {
            if p.is_aligned() {
                // SAFETY: the caller's contract, and `as_ref` maps null to `None`.
                unsafe { p.as_ref() }
            } else {
                None
            }
        }

        /// `p` as an exclusive reference: `None` where it is null or misaligned.
        ///
        /// # Safety
        ///
        /// Where it is neither, `p` points to a valid `T` that nothing else reaches meanwhile.
        unsafe fn exclusive<'a, T>(p: *mut T) -> Option<&'a mut T> {
            if p.is_aligned() {
                // SAFETY: as in `shared`.
                unsafe { p.as_mut() }
            } else {
                None
            }
        }

        /// A copy of what `p` points to: `None` where it is null or misaligned.
        ///
        /// # Safety
        ///
        /// Where it is neither, `p` points to a valid `T`.
        unsafe fn read<T>(p: *const T) -> Option<T> {
            if p.is_null() || !p.is_aligned() {
                None
            } else {
                // SAFETY: the caller's contract.
                Some(unsafe { p.read() })
            }
        }
    }
}

/// The module `c_api`, when the problem file asks for one.
pub(in crate::emit) fn items(plan: &Plan, fields: &[Field]) -> TokenStream {
    let Some(prefix) = &plan.problem.c_prefix else {
        return TokenStream::new();
    };
    let structs = structs(plan);
    let pointers = pointers();
    let codes = refusals(plan).into_iter().map(|r| {
        let (name, code) = (format_ident!("{}", r.name), r.code);
        quote!(SolveError::#name => #code,)
    });
    let functions = functions(plan, fields)
        .into_iter()
        .map(|f| wrapper(prefix, f));
    let doc = format!(
        " The C interface (`[c_api] prefix = \"{prefix}\"` in the problem file): the functions \
         `{prefix}_*` that `mpcgen emit --c-header` declares in a C header, each over the Rust \
         API of the same name, returning 0 or a negative error code."
    );
    quote! {
        #[doc = #doc]
        #[allow(unsafe_code)]
        pub mod c_api {
            use super::*;

            // C declares the solver as `SOLVER_BYTES` bytes aligned for a `double`, a
            // `uint64_t` and a pointer; the Rust type must fit in that on every target.
            const _: () = assert!(
                core::mem::size_of::<Solver>() <= SOLVER_BYTES
                    && core::mem::align_of::<Solver>() <= #SOLVER_ALIGN
            );

            #structs

            /// The C code of a refusal.
            fn code(e: SolveError) -> i32 {
                match e {
                    #(#codes)*
                }
            }

            #pointers

            #(#functions)*
        }
    }
}
