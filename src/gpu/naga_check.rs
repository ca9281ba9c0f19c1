//! Offline checks of the kernel with naga (no adapter needed): parse and
//! validate a variant, and read a struct's size as WGSL lays it out, so a
//! test can tie the `#[repr(C)]` mirrors to the shader.

use crate::sweep::Precision;
use wgpu::naga;

/// Parses and validates one variant's WGSL; f64 variants with the FLOAT64
/// capability (what SHADER_F64 grants), f32 variants without it; subgroup
/// operations allowed (what SUBGROUP grants).
pub fn parse_and_validate(src: &str, precision: Precision) -> Result<naga::Module, String> {
    let module = naga::front::wgsl::parse_str(src).map_err(|e| e.emit_to_string(src))?;
    let mut caps = naga::valid::Capabilities::default() | naga::valid::Capabilities::SUBGROUP;
    if precision == Precision::F64 {
        caps |= naga::valid::Capabilities::FLOAT64;
    }
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), caps)
        .validate(&module)
        .map_err(|e| e.emit_to_string(src))?;
    Ok(module)
}

/// Size in bytes of the named struct type (its WGSL span).
pub fn struct_size(module: &naga::Module, name: &str) -> Option<u32> {
    module.types.iter().find_map(|(_, ty)| match &ty.inner {
        naga::TypeInner::Struct { span, .. } if ty.name.as_deref() == Some(name) => Some(*span),
        _ => None,
    })
}
