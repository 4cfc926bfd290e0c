//! Prepared constants: each part of the model computes its own once per system, in f64,
//! and the evaluation converts them to its scalar (one value, or one per SIMD lane).
//!
//! [`constants!`] declares a part's constants from one list of fields and derives what every
//! set needs from that list, so that no field can be left out of a conversion or a lane
//! update: `map` (every constant through a function) and `update` (pairwise with another
//! set, to load one lane). Its `parts` form composes sets the same way.

/// Declare a set of constants, `struct Name { field, … }` with every field of type `T`, or a
/// composition of sets, `parts struct Name { field: Part, … }`, with `map` and `update`.
macro_rules! constants {
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident {
            $($(#[$field_meta:meta])* $field:ident),* $(,)?
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq)]
        $vis struct $name<T> {
            $($(#[$field_meta])* pub(crate) $field: T,)*
        }

        impl<T: Copy> $name<T> {
            /// Every constant through `f`.
            #[inline]
            pub(crate) fn map<U>(&self, f: &impl Fn(T) -> U) -> $name<U> {
                $name { $($field: f(self.$field),)* }
            }

            /// `f(mine, theirs)` for every pair of corresponding constants.
            pub(crate) fn update<U: Copy>(
                &mut self,
                other: &$name<U>,
                f: &mut impl FnMut(&mut T, U),
            ) {
                $(f(&mut self.$field, other.$field);)*
            }
        }
    };
    (
        $(#[$meta:meta])*
        parts $vis:vis struct $name:ident {
            $($(#[$field_meta:meta])* $field:ident: $part:ident),* $(,)?
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq)]
        $vis struct $name<T> {
            $($(#[$field_meta])* pub(crate) $field: $part<T>,)*
        }

        impl<T: Copy> $name<T> {
            /// Every constant of every part through `f`.
            #[inline]
            pub(crate) fn map<U>(&self, f: &impl Fn(T) -> U) -> $name<U> {
                $name { $($field: self.$field.map(f),)* }
            }

            /// `f(mine, theirs)` for every pair of corresponding constants.
            pub(crate) fn update<U: Copy>(
                &mut self,
                other: &$name<U>,
                f: &mut impl FnMut(&mut T, U),
            ) {
                $(self.$field.update(&other.$field, f);)*
            }
        }
    };
}

pub(crate) use constants;

#[cfg(test)]
mod tests {
    constants! {
        struct Pair { a, b }
    }
    constants! {
        parts struct Both { first: Pair, second: Pair }
    }

    #[test]
    fn map_and_update_reach_every_field() {
        let x = Both {
            first: Pair { a: 1, b: 2 },
            second: Pair { a: 3, b: 4 },
        };
        let doubled = x.map(&|v| 2 * v);
        assert_eq!(doubled.second.b, 8);
        let mut seen = Vec::new();
        let mut y = x;
        y.update(&doubled, &mut |mine, theirs| {
            seen.push(theirs);
            *mine += theirs;
        });
        assert_eq!(seen, [2, 4, 6, 8]);
        assert_eq!(y.first.a, 3);
    }
}
