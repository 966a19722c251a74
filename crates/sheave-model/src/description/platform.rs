//! The `[platform]` table: mass properties.

use super::Error;
use super::checker::Checker;
use super::limits::{MAX_INERTIA, MAX_MASS};
use super::schema::PlatformFile;
use crate::robot::Platform;
use nalgebra::{Matrix3, Vector3};

/// Validates the platform's mass, centre of gravity and inertia tensor.
pub(super) fn platform(p: &PlatformFile, ck: &Checker<'_>) -> Result<Platform, Error> {
    let mass = ck.positive_at_most(&p.mass, "platform.mass", "kg", MAX_MASS, "kg")?;
    let cog = ck.point(&p.center_of_gravity, "platform.center_of_gravity")?;
    let diag = ck.vec3(&p.inertia, "platform.inertia")?;
    if diag.iter().any(|&x| x <= 0.0) {
        return Err(ck.err(
            p.inertia.span(),
            "platform.inertia",
            format!(
                "principal moments must be positive, got {:?}",
                diag.as_slice()
            ),
            "give [ixx, iyy, izz] in kg m^2, each > 0",
        ));
    }
    ck.vec3_at_most(
        &p.inertia,
        "platform.inertia",
        ["ixx", "iyy", "izz"],
        MAX_INERTIA,
        "kg m^2",
    )?;
    let prod = match &p.inertia_products {
        Some(v) => ck.vec3_at_most(
            v,
            "platform.inertia_products",
            ["ixy", "ixz", "iyz"],
            MAX_INERTIA,
            "kg m^2",
        )?,
        None => Vector3::zeros(),
    };
    let inertia = Matrix3::new(
        diag.x, prod.x, prod.y, prod.x, diag.y, prod.z, prod.y, prod.z, diag.z,
    );
    if inertia.symmetric_eigenvalues().iter().any(|&e| e <= 0.0) {
        let span = p
            .inertia_products
            .as_ref()
            .map(|s| s.span())
            .unwrap_or(p.inertia.span());
        return Err(ck.err(
            span,
            "platform.inertia_products",
            "the inertia tensor is not positive definite".into(),
            "check the products of inertia",
        ));
    }
    Ok(Platform {
        mass,
        center_of_gravity: cog,
        inertia,
    })
}
