//! `mpc_solver!`: generates an embedded MPC solver from a TOML problem file at compile time.
//!
//! ```ignore
//! mod quad {
//!     mpcgen_macros::mpc_solver!("quad.toml");
//! }
//! ```
//!
//! The path is relative to the calling crate's `CARGO_MANIFEST_DIR`; the crate is rebuilt when
//! the file changes. The TOML may also be given inline, `mpc_solver!(inline = r#"..."#)`.
//! Every problem in the file becomes a compile error at the macro's argument that quotes the
//! file, line, column and message. This crate is a thin shell: all the work is
//! [`mpcgen::generate`], the same function behind `mpcgen emit`.

use std::path::PathBuf;

use proc_macro::TokenStream;
use proc_macro2::TokenStream as TokenStream2;
use quote::quote;
use syn::LitStr;
use syn::parse::{Parse, ParseStream};

/// Expands to the solver items for the problem file (see the crate docs).
#[proc_macro]
pub fn mpc_solver(input: TokenStream) -> TokenStream {
    expand(input.into())
        .unwrap_or_else(syn::Error::into_compile_error)
        .into()
}

/// The macro's argument.
enum Input {
    /// `"path.toml"`, relative to `CARGO_MANIFEST_DIR`.
    Path(LitStr),
    /// `inline = r#"..."#`.
    Inline(LitStr),
}

const USAGE: &str = "mpc_solver! expects a path string, e.g. mpc_solver!(\"quad.toml\"), or inline TOML, mpc_solver!(inline = r#\"...\"#)";

impl Parse for Input {
    fn parse(input: ParseStream) -> syn::Result<Self> {
        let parsed = if input.peek(LitStr) {
            Input::Path(input.parse()?)
        } else if input.peek(syn::Ident) {
            let key: syn::Ident = input.parse()?;
            if key != "inline" {
                return Err(syn::Error::new(key.span(), USAGE));
            }
            input.parse::<syn::Token![=]>()?;
            Input::Inline(
                input
                    .parse()
                    .map_err(|e| syn::Error::new(e.span(), USAGE))?,
            )
        } else {
            return Err(input.error(USAGE));
        };
        if !input.is_empty() {
            return Err(input.error(USAGE));
        }
        Ok(parsed)
    }
}

fn expand(input: TokenStream2) -> syn::Result<TokenStream2> {
    let input: Input = syn::parse2(input).map_err(|e| {
        if e.to_string() == USAGE {
            e
        } else {
            syn::Error::new(e.span(), USAGE)
        }
    })?;
    let (lit, source, name, tracked) = match input {
        Input::Inline(lit) => {
            let source = lit.value();
            (lit, source, "<inline>".to_owned(), None)
        }
        Input::Path(lit) => {
            let dir = std::env::var_os("CARGO_MANIFEST_DIR")
                .map(PathBuf::from)
                .ok_or_else(|| {
                    syn::Error::new(
                        lit.span(),
                        "CARGO_MANIFEST_DIR is not set; build with cargo",
                    )
                })?;
            let path = dir.join(lit.value());
            let source = std::fs::read_to_string(&path).map_err(|e| {
                syn::Error::new(lit.span(), format!("couldn't read {}: {e}", path.display()))
            })?;
            (lit.clone(), source, lit.value(), Some(path))
        }
    };
    let generated =
        mpcgen::generate(&source, &name).map_err(|e| syn::Error::new(lit.span(), e.to_string()))?;
    let items = generated.items;
    // Stable proc macros cannot emit a warning, but a use of a deprecated item can: one per
    // warning, at the macro's argument, with the warning as its note.
    let warnings = generated.warnings.iter().map(|w| {
        let note = format!("mpcgen: {name}: {w}");
        quote::quote_spanned! {lit.span()=>
            const _: () = {
                #[deprecated(note = #note)]
                struct MpcgenWarning;
                let _ = MpcgenWarning;
            };
        }
    });
    // Makes cargo rebuild the calling crate when the file changes.
    let track = tracked.map(|path| {
        let path = path.to_string_lossy().into_owned();
        quote!(
            const _: &[u8] = include_bytes!(#path);
        )
    });
    Ok(quote! {
        #items
        #track
        #(#warnings)*
    })
}
