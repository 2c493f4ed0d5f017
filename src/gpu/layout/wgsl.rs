//! One description of each struct the host shares with the shaders, from which follow the
//! Rust `#[repr(C)]` struct, the WGSL declaration and the WGSL constructor of a value (the
//! baked shader's constants), all in the order of one field list: `gpu_structs!`.
//!
//! Why a declarative macro: the field list is written once, in Rust, next to the doc comments
//! that explain it; the WGSL follows from it with nothing to install or run at build time
//! (vello's approach of reading bindings back from naga, `encase` and `wgsl_to_wgpu` each keep
//! a second description or a build step). What the macro cannot know, the WGSL type's size
//! and alignment rules, [`super::check_module`] checks against naga's own layout of the composed
//! shader, so that a declaration that lays out differently from the Rust struct (a
//! `vec3<f32>` followed by another `vec3<f32>`, which WGSL aligns to 16 bytes and Rust packs
//! at 12; a field moved or retyped in a copy of the WGSL) is an error, not a wrong image.

use std::fmt::Write;

/// A field type that the shaders read: its WGSL type and how a value of it is written as a
/// WGSL expression.
pub trait WgslValue {
    /// The WGSL type, e.g. `vec3<f32>`.
    const TYPE: &'static str;
    /// The value as a WGSL expression; an f32 as `bitcast<f32>(0x...u)`, its exact bits.
    fn literal(&self) -> String;
}

/// An f32 as the WGSL expression of its exact bits.
pub fn f32_literal(v: f32) -> String {
    format!("bitcast<f32>({:#010x}u)", v.to_bits())
}

impl WgslValue for f32 {
    const TYPE: &'static str = "f32";
    fn literal(&self) -> String {
        f32_literal(*self)
    }
}

impl WgslValue for u32 {
    const TYPE: &'static str = "u32";
    fn literal(&self) -> String {
        format!("{self}u")
    }
}

macro_rules! vector {
    ($($t:ty, $wgsl:literal;)*) => {$(
        impl WgslValue for $t {
            const TYPE: &'static str = $wgsl;
            fn literal(&self) -> String {
                let parts: Vec<String> = self.iter().map(WgslValue::literal).collect();
                format!("{}({})", $wgsl, parts.join(", "))
            }
        }
    )*};
}

vector! {
    [f32; 3], "vec3<f32>";
    [f32; 4], "vec4<f32>";
    [u32; 4], "vec4<u32>";
}

/// One field of a shared struct.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Member {
    /// Its name, the same on both sides.
    pub name: &'static str,
    /// Its WGSL type.
    pub wgsl: &'static str,
    /// Its byte offset in the Rust struct.
    pub offset: usize,
    /// Its doc comment, written above it in the WGSL declaration too.
    pub doc: &'static [&'static str],
}

/// A struct shared with the shaders (`gpu_structs!`).
pub trait GpuStruct: bytemuck::Pod {
    /// The name, the same on both sides.
    const NAME: &'static str;
    /// The fields in order, with their Rust offsets.
    fn members() -> Vec<Member>;
    /// The WGSL constructor of this value, its fields in the order of [`GpuStruct::members`].
    fn literal(&self) -> String;
}

/// The WGSL declaration of `T`, each field under its doc comment.
pub fn declaration<T: GpuStruct>() -> String {
    let mut s = format!("struct {} {{\n", T::NAME);
    for m in T::members() {
        for line in m.doc {
            let _ = writeln!(s, "    //{}", line.trim_end());
        }
        let _ = writeln!(s, "    {}: {},", m.name, m.wgsl);
    }
    s.push_str("}\n");
    s
}

/// Defines structs shared with the shaders from one field list each: the `#[repr(C)]` Pod
/// struct and its [`GpuStruct`] implementation; and `declarations()`, the WGSL of them all,
/// and `layouts()`, their Rust sizes and members, for [`super::check_module`].
macro_rules! gpu_structs {
    ($(
        $(#[$meta:meta])*
        pub struct $name:ident {
            $( $(#[doc = $doc:literal])* pub $field:ident : $ty:ty, )*
        }
    )*) => {
        $(
            $(#[$meta])*
            #[repr(C)]
            #[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
            pub struct $name {
                $( $(#[doc = $doc])* pub $field: $ty, )*
            }

            impl $crate::gpu::layout::wgsl::GpuStruct for $name {
                const NAME: &'static str = stringify!($name);
                fn members() -> Vec<$crate::gpu::layout::wgsl::Member> {
                    vec![$($crate::gpu::layout::wgsl::Member {
                        name: stringify!($field),
                        wgsl: <$ty as $crate::gpu::layout::wgsl::WgslValue>::TYPE,
                        offset: std::mem::offset_of!($name, $field),
                        doc: &[$($doc),*],
                    }),*]
                }
                fn literal(&self) -> String {
                    let parts: Vec<String> = vec![
                        $($crate::gpu::layout::wgsl::WgslValue::literal(&self.$field)),*
                    ];
                    format!("{}({})", stringify!($name), parts.join(", "))
                }
            }
        )*

        /// The WGSL declarations of every shared struct, in order (composed into the shaders
        /// at `//#insert structs`).
        pub fn declarations() -> String {
            let parts: Vec<String> =
                vec![$($crate::gpu::layout::wgsl::declaration::<$name>()),*];
            parts.join("\n")
        }

        /// Every shared struct's name, Rust size and members.
        pub fn layouts() -> Vec<(&'static str, usize, Vec<$crate::gpu::layout::wgsl::Member>)> {
            use $crate::gpu::layout::wgsl::GpuStruct;
            vec![$((
                stringify!($name),
                std::mem::size_of::<$name>(),
                $name::members(),
            )),*]
        }
    };
}
pub(crate) use gpu_structs;
