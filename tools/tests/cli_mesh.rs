//! `imsynth mesh`: every modelling kind and primitive exports as an OBJ that our own loader
//! reads back with the same triangles; bad parameters exit 65 naming the field, malformed
//! ones exit 2.

use std::process::Command;

fn imsynth(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_imsynth"))
        .args(args)
        .output()
        .expect("run imsynth")
}

fn temp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("imsynth-cli-mesh-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

#[test]
fn every_kind_exports_an_obj_that_reads_back() {
    let cases: &[(&str, &[&str])] = &[
        ("sphere", &["radius=2", "npv=9", "nph=12"]),
        ("torus", &[]),
        ("subdivided_cube", &["npx=3"]),
        (
            "bezier_surface",
            &[
                "count_u=2",
                "count_v=2",
                "points=[[0,0,0],[1,0,0],[0,0,1],[1,1,1]]",
            ],
        ),
        (
            "bspline_surface",
            &[
                "count_u=3",
                "count_v=3",
                "order_u=3",
                "order_v=3",
                "points=[[0,0,0],[1,0,0],[2,0,0],[0,1,1],[1,2,1],[2,1,1],[0,0,2],[1,0,2],[2,0,2]]",
            ],
        ),
        (
            "bilinear",
            &[
                "corners=[[0,0,0],[1,0,0],[0,0,1],[1,1,1]]",
                "div_u=4",
                "div_v=4",
            ],
        ),
        (
            "ruled",
            &[
                "order=2",
                "curve0=[[0,0,0],[1,0,0]]",
                "curve1=[[0,1,1],[1,1,1]]",
            ],
        ),
        (
            "revolution",
            &["order=2", "points=[[0,0,0],[1,0.5,0],[0,1,0]]"],
        ),
        (
            "translational_sweep",
            &["order=2", "curve=[[0,0],[1,0],[1,1],[0,1]]", "distance=2"],
        ),
        (
            "rotational_sweep",
            &[
                "order=2",
                "curve=[[1,0],[2,0],[2,1],[1,1]]",
                "angle_deg=360",
            ],
        ),
        (
            "conical_sweep",
            &[
                "order=2",
                "curve=[[0,0],[1,0],[1,1],[0,1]]",
                "apex=[0.5,0.5,2]",
            ],
        ),
        ("terrain", &["levels=4", "epsilon=0.1", "seed=5"]),
        ("heightfield", &["levels=3"]),
        (
            "mountain",
            &[
                "corners=[[0,0,0],[1,0,0],[0,0,1],[1,0,1]]",
                "div_u=8",
                "div_v=8",
            ],
        ),
    ];
    for (kind, params) in cases {
        let out = temp(&format!("{kind}.obj"));
        let mut args = vec!["mesh", kind];
        args.extend_from_slice(params);
        let out_str = out.to_string_lossy().into_owned();
        args.extend(["--out", &out_str]);
        let r = imsynth(&args);
        assert!(
            r.status.success(),
            "{kind}: {}",
            String::from_utf8_lossy(&r.stderr)
        );
        let said = String::from_utf8_lossy(&r.stdout);
        let triangles: usize = said
            .split('(')
            .nth(1)
            .and_then(|s| s.split(' ').next())
            .and_then(|n| n.parse().ok())
            .expect("count printed");
        let import = imsynth_scene::io::obj::load_obj(&out).expect("our OBJ reads back");
        assert_eq!(import.mesh.triangles.len(), triangles, "{kind}");
        assert!(triangles > 0, "{kind}");
        import.mesh.validate().expect("valid mesh");
    }
}

#[test]
fn bad_parameters_exit_65_naming_the_field_and_malformed_ones_exit_2() {
    let out = temp("bad.obj");
    let out = out.to_string_lossy();
    let r = imsynth(&["mesh", "sphere", "radius=-1", "--out", &out]);
    assert_eq!(r.status.code(), Some(65));
    assert!(
        String::from_utf8_lossy(&r.stderr).contains("objects[0].radius"),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    let r = imsynth(&["mesh", "terrain", "epsilon=-2", "--out", &out]);
    assert_eq!(r.status.code(), Some(65));
    let r = imsynth(&["mesh", "sphere", "radius", "--out", &out]);
    assert_eq!(r.status.code(), Some(2));
    let r = imsynth(&["mesh", "sphere", "count_u=3", "--out", &out]);
    assert_eq!(
        r.status.code(),
        Some(65),
        "a field of another kind is refused"
    );
    assert!(
        !std::path::Path::new(&*out).exists(),
        "nothing is written on error"
    );
}
