//! `slipguard gsfs`: build the grasp spatial force space and store it.

use crate::cli::CliError;
use slipguard::grasp::{BuildStats, Gsfs, GsfsKind};
use slipguard::io::InputError;
use slipguard::io::gsfs_json;
use slipguard::io::write_text;
use slipguard::io::{GraspSpec, read_grasp};

use crate::cli::GsfsArgs;

/// Builds the GSFS of a grasp file; a grasp whose GSFS cannot be built is bad input.
pub fn build(
    spec: &GraspSpec,
    grasp_path: &std::path::Path,
) -> Result<(Gsfs, BuildStats), InputError> {
    Gsfs::build(&spec.contacts, &spec.gsfs)
        .map_err(|e| InputError::field(grasp_path, None, "contact", e.to_string()))
}

/// Runs `slipguard gsfs`.
pub fn run(args: &GsfsArgs) -> Result<(), CliError> {
    let spec = read_grasp(&args.grasp)?;
    let (g, st) = build(&spec, &args.grasp)?;
    let kind = match g.kind() {
        GsfsKind::Polytope => "polytope (bounded normal forces)",
        GsfsKind::Cone => "polyhedral cone (resting contacts)",
    };
    println!("grasp       {}", args.grasp.display());
    println!(
        "contacts    {} ({} pyramid edges each, torque scale {} m)",
        spec.contacts.len(),
        spec.gsfs.edges,
        spec.gsfs.torque_scale
    );
    println!("GSFS        {kind}, {}-dimensional", st.dim);
    println!("facets      {}", st.facets);
    println!("equalities  {}", st.equalities);
    println!("vertices    {}", st.vertices);
    println!("build time  {:.3} ms", st.build_time.as_secs_f64() * 1e3);
    match g.kind() {
        GsfsKind::Polytope => println!(
            "quality     {:.6} N (Ferrari–Canny: largest ball about the origin, scaled wrench)",
            g.quality()
        ),
        GsfsKind::Cone => println!(
            "quality     0 (a cone: the origin is its apex; margins are measured on w/|w|)"
        ),
    }
    if let Some(out) = &args.output {
        let text = gsfs_json(&g).map_err(|source| CliError::Json {
            path: out.clone(),
            source,
        })?;
        write_text(out, &text)?;
        println!("stored      {}", out.display());
    }
    Ok(())
}
