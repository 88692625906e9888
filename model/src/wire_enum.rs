//! Wire enums: an enum whose values travel as integers in a `#[repr(C)]` field, with its
//! conversions written once. Every such enum is declared through [`wire_enum!`], which gives
//! it `TryFrom<repr>` (an unknown value is an [`UnknownValue`] naming the enum) and
//! `From<Self> for repr`, so that a field is decoded once where it is read and written
//! without an `as` cast.

/// A wire field holds a value that this version of uavsim does not know.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("{value} is not a known {what}")]
pub struct UnknownValue {
    /// The enum the field holds (`CommandKind`, `RunPhase`, ...).
    pub what: &'static str,
    /// The value found.
    pub value: u32,
}

/// Declares a `#[repr(u8/u16/u32)]` enum with explicit discriminants, and its conversions
/// from and to the integer that carries it (for the wire enums of every crate).
#[macro_export]
macro_rules! wire_enum {
    (
        $(#[$meta:meta])*
        pub enum $name:ident: $repr:ident {
            $($(#[$variant_meta:meta])* $variant:ident = $value:literal,)+
        }
    ) => {
        $(#[$meta])*
        #[repr($repr)]
        pub enum $name {
            $($(#[$variant_meta])* $variant = $value,)+
        }

        impl ::core::convert::TryFrom<$repr> for $name {
            type Error = $crate::wire_enum::UnknownValue;

            fn try_from(value: $repr) -> Result<Self, Self::Error> {
                match value {
                    $($value => Ok(Self::$variant),)+
                    _ => Err($crate::wire_enum::UnknownValue {
                        what: stringify!($name),
                        value: value.into(),
                    }),
                }
            }
        }

        impl From<$name> for $repr {
            fn from(value: $name) -> $repr {
                value as $repr
            }
        }
    };
}

pub use crate::wire_enum;

#[cfg(test)]
mod tests {
    wire_enum! {
        /// A test enum.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum Colour: u8 {
            /// Red.
            Red = 1,
            /// Blue.
            Blue = 7,
        }
    }

    #[test]
    fn every_value_goes_both_ways_and_others_are_named() {
        for colour in [Colour::Red, Colour::Blue] {
            assert_eq!(Colour::try_from(u8::from(colour)), Ok(colour));
        }
        assert_eq!(u8::from(Colour::Blue), 7);
        for unknown in [0u8, 2, 6, 8, 255] {
            let error = Colour::try_from(unknown).unwrap_err();
            assert_eq!(
                error,
                super::UnknownValue {
                    what: "Colour",
                    value: u32::from(unknown)
                }
            );
            assert_eq!(
                error.to_string(),
                format!("{unknown} is not a known Colour")
            );
        }
    }
}
