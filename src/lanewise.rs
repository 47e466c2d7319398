//! States written once for one ray and for the lanes of a packet.
//!
//! A walk's state (a ray's frame, a family's crossing state) is one struct generic over its
//! numbers `T`, its indices `I` and its masks `M`: `f64`, `i32` and `bool` for one ray, the
//! lane type for a packet, per-lane columns while a packet is set up. [`Lanewise`] maps such
//! a state to the same struct of other types, field by field, and the [`lanewise!`] macro
//! writes it from one list of the struct's fields by kind, so that the scalar walker, the
//! packets and their set-up cannot disagree on what a state holds.

/// A state whose numbers (`T`), indices (`I`) and masks (`M`) can be mapped, field by
/// field, into the same struct of other types. A struct without indices or masks takes
/// any `I` or `M`.
pub(crate) trait Lanewise<T, I, M> {
    /// The same struct with numbers `U`, indices `J` and masks `N`.
    type To<U, J, N>;

    /// The same state with every number mapped by `f`, every index by `g` and every mask
    /// by `m`.
    fn map<U, J, N>(
        &self,
        f: impl Fn(&T) -> U,
        g: impl Fn(&I) -> J,
        m: impl Fn(&M) -> N,
    ) -> Self::To<U, J, N>;

    /// Applies `f` to every number of `self` and the same number of `other`, `g` to their
    /// indices and `m` to their masks.
    fn zip_with<U, J, N>(
        &mut self,
        other: &Self::To<U, J, N>,
        f: impl Fn(&mut T, &U),
        g: impl Fn(&mut I, &J),
        m: impl Fn(&mut M, &N),
    );
}

/// The index map of a state that has no indices (for [`Lanewise::map`]).
pub(crate) fn no_indices(_: &()) {}

/// The index pairing of states that have no indices (for [`Lanewise::zip_with`]).
pub(crate) fn no_index_pairs(_: &mut (), _: &()) {}

/// Implements [`Lanewise`] for a struct from its fields by kind:
///
/// ```ignore
/// lanewise! {
///     impl Shells<'g, T, I, M> => Shells<'g, U, J, N> {
///         axis: copy, line: nest, idx: index, outbound: mask, next: number, after: number,
///     }
/// }
/// ```
///
/// Kinds: `number` (a `T`), `numbers` (an array of `T`), `index` (an `I`), `mask` (an `M`),
/// `nest` (a field that is itself [`Lanewise`] over the same `T`, `I`, `M`), `copy` (kept
/// as it is, such as a reference to the grid). Every field must be listed: `map` builds the
/// struct, so a missing one does not compile. The struct's parameters are named `T`, `I`
/// and `M` (those it has), the mapped struct's `U`, `J` and `N`.
macro_rules! lanewise {
    (
        impl $name:ident<$($lt:lifetime,)? $($p:ident),*> => $to:ident<$($tlt:lifetime,)? $($tp:ident),*> {
            $($field:ident: $kind:ident),* $(,)?
        }
    ) => {
        impl<$($lt,)? T, I, M> $crate::lanewise::Lanewise<T, I, M> for $name<$($lt,)? $($p),*> {
            type To<U, J, N> = $to<$($tlt,)? $($tp),*>;

            #[inline(always)]
            fn map<U, J, N>(
                &self,
                f: impl Fn(&T) -> U,
                g: impl Fn(&I) -> J,
                m: impl Fn(&M) -> N,
            ) -> $to<$($tlt,)? $($tp),*> {
                let _ = (&f, &g, &m);
                $to {
                    $($field: $crate::lanewise::lanewise!(@map $kind, self.$field, f, g, m)),*
                }
            }

            #[inline(always)]
            fn zip_with<U, J, N>(
                &mut self,
                other: &$to<$($tlt,)? $($tp),*>,
                f: impl Fn(&mut T, &U),
                g: impl Fn(&mut I, &J),
                m: impl Fn(&mut M, &N),
            ) {
                let _ = (&f, &g, &m, other);
                $($crate::lanewise::lanewise!(@zip $kind, self.$field, other.$field, f, g, m);)*
            }
        }
    };
    (@map number, $x:expr, $f:ident, $g:ident, $m:ident) => { $f(&$x) };
    (@map numbers, $x:expr, $f:ident, $g:ident, $m:ident) => {
        ::std::array::from_fn(|k| $f(&$x[k]))
    };
    (@map index, $x:expr, $f:ident, $g:ident, $m:ident) => { $g(&$x) };
    (@map mask, $x:expr, $f:ident, $g:ident, $m:ident) => { $m(&$x) };
    (@map nest, $x:expr, $f:ident, $g:ident, $m:ident) => {
        $crate::lanewise::Lanewise::map(&$x, &$f, &$g, &$m)
    };
    (@map copy, $x:expr, $f:ident, $g:ident, $m:ident) => { $x };
    (@zip number, $x:expr, $y:expr, $f:ident, $g:ident, $m:ident) => { $f(&mut $x, &$y) };
    (@zip numbers, $x:expr, $y:expr, $f:ident, $g:ident, $m:ident) => {
        for (a, b) in $x.iter_mut().zip(&$y) {
            $f(a, b);
        }
    };
    (@zip index, $x:expr, $y:expr, $f:ident, $g:ident, $m:ident) => { $g(&mut $x, &$y) };
    (@zip mask, $x:expr, $y:expr, $f:ident, $g:ident, $m:ident) => { $m(&mut $x, &$y) };
    (@zip nest, $x:expr, $y:expr, $f:ident, $g:ident, $m:ident) => {
        $crate::lanewise::Lanewise::zip_with(&mut $x, &$y, &$f, &$g, &$m)
    };
    (@zip copy, $x:expr, $y:expr, $f:ident, $g:ident, $m:ident) => {};
}

pub(crate) use lanewise;
