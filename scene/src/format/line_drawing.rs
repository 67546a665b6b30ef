//! `[[objects.virtual_lights]]`, `line_combination`, `[[objects.edge_attributes]]` and
//! `non_manifold` to `imsynth_kernel::line_drawing::virtual_light::LineConfig` (thesis 2.3.2,
//! 3.2.1 and Appendix A.2; the mapping of A.2's fields is in docs/line_drawing.md).

use glam::{DVec3, Vec3};
use imsynth_kernel::line_drawing::adjacency::NonManifold;
use imsynth_kernel::line_drawing::layout::{MAX_LIGHTS, MAX_TERMS};
use imsynth_kernel::line_drawing::virtual_light::{
    Anchor, Bound, Combination, Condition, Conditions, EdgeAttribute, EdgeRule, EdgeSet,
    Illumination, LightSpec, LineConfig, Op, ReflectionOp, Relation, Selection, Source, Term,
    VirtualLight,
};

use super::check::{finite, invalid, Invalid};
use super::file::{
    AnchorName, ConditionEntry, EdgeAttributeName, EdgeSetName, IlluminationName, NonManifoldName,
    ObjectEntry, OpName, ReflectionName, RelationName, SelectName, VirtualLightEntry,
};
use super::locate::FieldPath;

/// The line configuration of object `entry`; `path` is `objects[i]`.
///
/// # Errors
/// A missing, conflicting or invalid field, named.
pub fn build_line_config(entry: &ObjectEntry, path: &FieldPath) -> Result<LineConfig, Invalid> {
    let lights_path = path.key("virtual_lights");
    if entry.virtual_lights.len() > MAX_LIGHTS {
        return invalid(
            &lights_path,
            format!(
                "{} virtual lights, at most {MAX_LIGHTS} per object",
                entry.virtual_lights.len()
            ),
        );
    }
    let lights = if entry.virtual_lights.is_empty() {
        vec![LightSpec::external()]
    } else {
        entry
            .virtual_lights
            .iter()
            .enumerate()
            .map(|(i, l)| light(l, &lights_path.index(i)))
            .collect::<Result<Vec<_>, _>>()?
    };
    let light_index = |p: &FieldPath, l: usize| {
        if l < lights.len() {
            Ok(l)
        } else {
            invalid(
                p,
                format!("light {l} does not exist ({} defined)", lights.len()),
            )
        }
    };
    let combination_path = path.key("line_combination");
    let combination = if entry.line_combination.is_empty() {
        None
    } else {
        if entry.line_combination.len() > MAX_TERMS {
            return invalid(
                &combination_path,
                format!(
                    "{} terms, at most {MAX_TERMS}",
                    entry.line_combination.len()
                ),
            );
        }
        let mut terms = Vec::with_capacity(entry.line_combination.len());
        for (k, t) in entry.line_combination.iter().enumerate() {
            let p = combination_path.index(k);
            if k == 0 && t.op.is_some() {
                return invalid(&p.key("op"), "the first term has no operator");
            }
            let op = match t.op {
                Some(OpName::And) => Op::And,
                Some(OpName::Or) | None => Op::Or,
            };
            let term = Term {
                light: light_index(&p.key("light"), t.light)?,
                selected: t.selected.unwrap_or(true),
            };
            terms.push((op, term));
        }
        let first = terms.remove(0).1;
        Some(Combination { first, rest: terms })
    };
    let mut edge_rules = Vec::with_capacity(entry.edge_attributes.len());
    for (k, e) in entry.edge_attributes.iter().enumerate() {
        let p = path.key("edge_attributes").index(k);
        let given = [e.edges.is_some(), e.pairs.is_some(), e.inside.is_some()];
        if given.iter().filter(|&&g| g).count() != 1 {
            return invalid(&p, "needs exactly one of edges, pairs and inside");
        }
        let edges = match (e.edges, &e.pairs, &e.inside) {
            (Some(EdgeSetName::All), _, _) => EdgeSet::All,
            (Some(EdgeSetName::Border), _, _) => EdgeSet::Border,
            (_, Some(pairs), _) => EdgeSet::Pairs(pairs.clone()),
            (_, _, Some(b)) => {
                let corner = |name: &str, v: [f64; 3]| -> Result<Vec3, Invalid> {
                    let q = p.key("inside").key(name);
                    for x in v {
                        finite(&q, x)?;
                    }
                    Ok(DVec3::from_array(v).as_vec3())
                };
                EdgeSet::Inside {
                    min: corner("min", b.min)?,
                    max: corner("max", b.max)?,
                }
            }
            _ => return invalid(&p, "needs exactly one of edges, pairs and inside"),
        };
        let light = match e.light {
            Some(l) => Some(light_index(&p.key("light"), l)?),
            None => None,
        };
        edge_rules.push(EdgeRule {
            edges,
            light,
            attribute: match e.attribute {
                EdgeAttributeName::Always => EdgeAttribute::Always,
                EdgeAttributeName::Never => EdgeAttribute::Never,
                EdgeAttributeName::Depends => EdgeAttribute::Depends,
            },
        });
    }
    let config = LineConfig {
        lights,
        combination,
        edge_rules,
        non_manifold: match entry.non_manifold {
            Some(NonManifoldName::Split) => NonManifold::Split,
            Some(NonManifoldName::Error) | None => NonManifold::Error,
        },
    };
    // The checks above name every field; this one keeps the two rule sets from drifting.
    config.validate().map_err(|e| Invalid {
        field: lights_path.clone(),
        message: e.to_string(),
    })?;
    Ok(config)
}

fn vector(path: &FieldPath, v: [f64; 3]) -> Result<DVec3, Invalid> {
    for x in v {
        finite(path, x)?;
    }
    Ok(DVec3::from_array(v))
}

/// One virtual light; `path` is `objects[i].virtual_lights[k]`.
fn light(l: &VirtualLightEntry, path: &FieldPath) -> Result<LightSpec, Invalid> {
    let observer = l.observer.unwrap_or(false);
    let sources = [l.direction.is_some(), l.position.is_some(), observer];
    if sources.iter().filter(|&&s| s).count() > 1 {
        return invalid(
            path,
            "give at most one of direction, position and observer = true",
        );
    }
    let source = match (l.direction, l.position) {
        (Some(d), _) => {
            let p = path.key("direction");
            let d = vector(&p, d)?;
            if d == DVec3::ZERO {
                return invalid(&p, "a direction must not be zero");
            }
            Source::Direction(d)
        }
        (_, Some(q)) => Source::Position(vector(&path.key("position"), q)?),
        _ => Source::Eye,
    };
    if source == Source::Eye && l.anchor.is_some() {
        return invalid(
            &path.key("anchor"),
            "the observer light has no coordinates to anchor",
        );
    }
    let illumination = match l.illumination {
        Some(IlluminationName::Specular) => {
            let p = path.key("exponent");
            let Some(n) = l.exponent else {
                return invalid(&p, "a specular light needs an exponent");
            };
            if !(finite(&p, n)? >= 0.0) {
                return invalid(&p, format!("must be >= 0, got {n}"));
            }
            Illumination::Specular { exponent: n }
        }
        Some(IlluminationName::Diffuse) | None => {
            if l.exponent.is_some() {
                return invalid(
                    &path.key("exponent"),
                    "only a specular light has an exponent",
                );
            }
            Illumination::Diffuse
        }
    };
    let has_conditions = l.face1.is_some()
        || l.face2.is_some()
        || l.normals.is_some()
        || l.relation.is_some()
        || l.reflection.is_some()
        || l.reflection_range.is_some();
    let select = l.select.unwrap_or(if has_conditions {
        SelectName::Conditions
    } else {
        SelectName::Contour
    });
    let selection = match select {
        SelectName::Contour => {
            if has_conditions {
                return invalid(
                    &path.key("select"),
                    "a contour light takes no face1, face2, normals, relation or reflection",
                );
            }
            Selection::Contour
        }
        SelectName::Conditions => {
            let cond = |name: &str, c: &Option<ConditionEntry>, lo: f64, hi: f64| {
                c.as_ref().map_or(Ok(Condition::ANY), |c| {
                    condition(c, &path.key(name), lo, hi)
                })
            };
            if l.reflection_range.is_some() != l.reflection.is_some() {
                return invalid(
                    &path.key("reflection"),
                    "reflection and reflection_range come together",
                );
            }
            Selection::Conditions(Conditions {
                face1: cond("face1", &l.face1, 0.0, 180.0)?,
                face2: cond("face2", &l.face2, 0.0, 180.0)?,
                normals: cond("normals", &l.normals, -180.0, 180.0)?,
                relation: match l.relation {
                    Some(RelationName::Less) => Relation::Less,
                    Some(RelationName::Greater) => Relation::Greater,
                    Some(RelationName::Equal) => Relation::Equal,
                    Some(RelationName::Any) | None => Relation::Any,
                },
                reflection: match l.reflection {
                    Some(ReflectionName::AbsSumOfAbs) => ReflectionOp::AbsSumOfAbs,
                    Some(ReflectionName::AbsDiffOfAbs) => ReflectionOp::AbsDiffOfAbs,
                    Some(ReflectionName::AbsSum) => ReflectionOp::AbsSum,
                    Some(ReflectionName::AbsDiff) | None => ReflectionOp::AbsDiff,
                    Some(ReflectionName::Sum) => ReflectionOp::Sum,
                    Some(ReflectionName::Diff) => ReflectionOp::Diff,
                    Some(ReflectionName::ReverseDiff) => ReflectionOp::ReverseDiff,
                },
                reflection_range: cond("reflection_range", &l.reflection_range, -2.0, 2.0)?,
            })
        }
    };
    Ok(LightSpec {
        light: VirtualLight {
            illumination,
            source,
            anchor: match l.anchor {
                Some(AnchorName::Object) => Anchor::Object,
                Some(AnchorName::Observer) => Anchor::Observer,
                Some(AnchorName::World) | None => Anchor::World,
            },
        },
        selection,
    })
}

/// A.2's operators as a [`Condition`]: `gt`/`ge` the lower bound, `lt`/`le` the upper, `eq` an
/// inclusive interval of one value, `ne` its negation; every value in `[lo, hi]`.
fn condition(c: &ConditionEntry, path: &FieldPath, lo: f64, hi: f64) -> Result<Condition, Invalid> {
    let check = |name: &str, v: Option<f64>| -> Result<Option<f64>, Invalid> {
        match v {
            Some(x) if !(lo..=hi).contains(&x) => {
                invalid(&path.key(name), format!("must be in [{lo}, {hi}], got {x}"))
            }
            other => Ok(other),
        }
    };
    let (gt, ge, lt, le) = (
        check("gt", c.gt)?,
        check("ge", c.ge)?,
        check("lt", c.lt)?,
        check("le", c.le)?,
    );
    let (eq, ne) = (check("eq", c.eq)?, check("ne", c.ne)?);
    let bound = |value: f64, inclusive: bool| Bound { value, inclusive };
    if gt.is_some() && ge.is_some() {
        return invalid(path, "give at most one of gt and ge");
    }
    if lt.is_some() && le.is_some() {
        return invalid(path, "give at most one of lt and le");
    }
    let ranged = gt.is_some() || ge.is_some() || lt.is_some() || le.is_some();
    match (eq, ne) {
        (Some(_), Some(_)) => invalid(path, "give at most one of eq and ne"),
        (Some(_), _) | (_, Some(_)) if ranged => invalid(path, "eq and ne take no other bound"),
        (Some(v), None) | (None, Some(v)) => Ok(Condition {
            lower: Some(bound(v, true)),
            upper: Some(bound(v, true)),
            negate: ne.is_some(),
        }),
        (None, None) => Ok(Condition {
            lower: gt.map(|v| bound(v, false)).or(ge.map(|v| bound(v, true))),
            upper: lt.map(|v| bound(v, false)).or(le.map(|v| bound(v, true))),
            negate: false,
        }),
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::super::{parse_scene, Overrides};
    use super::*;

    fn configs(objects: &str) -> Vec<LineConfig> {
        let text =
            format!("[camera]\nlook_at = {{ eye = [0, 0, 3], target = [0, 0, 0] }}\n{objects}");
        parse_scene(
            &text,
            Path::new("t.toml"),
            Path::new(""),
            &Overrides::default(),
        )
        .expect("scene")
        .lines
    }

    #[test]
    fn objects_without_virtual_lights_get_the_external_sketches() {
        let c = configs("[[objects]]\nkind = \"sphere\"\n[[objects]]\nkind = \"cube\"\n");
        assert_eq!(c, vec![LineConfig::default(), LineConfig::default()]);
    }

    #[test]
    fn every_field_maps_onto_the_kernel_configuration() {
        let c = configs(
            "[[objects]]\nkind = \"cube\"\nnon_manifold = \"split\"\n\
             line_combination = [{ light = 0 }, { op = \"and\", light = 1, selected = false }, { op = \"or\", light = 2 }]\n\
             [[objects.virtual_lights]]\nobserver = true\n\
             [[objects.virtual_lights]]\nillumination = \"specular\"\nexponent = 8\nposition = [1, 2, 3]\nanchor = \"object\"\n\
             face1 = { ge = 10, lt = 80 }\nface2 = { ne = 90 }\nnormals = { gt = 30 }\nrelation = \"less\"\n\
             reflection = \"reverse_diff\"\nreflection_range = { le = 0.5 }\n\
             [[objects.virtual_lights]]\ndirection = [0, 1, 0]\nanchor = \"observer\"\n\
             [[objects.edge_attributes]]\nedges = \"border\"\nattribute = \"never\"\n\
             [[objects.edge_attributes]]\npairs = [[0, 1]]\nlight = 2\nattribute = \"always\"\n\
             [[objects.edge_attributes]]\ninside = { min = [-1, -1, -1], max = [0, 0, 0] }\nattribute = \"depends\"\n",
        );
        let b = |value: f64, inclusive: bool| Some(Bound { value, inclusive });
        let expected = LineConfig {
            lights: vec![
                LightSpec::external(),
                LightSpec {
                    light: VirtualLight {
                        illumination: Illumination::Specular { exponent: 8.0 },
                        source: Source::Position(DVec3::new(1.0, 2.0, 3.0)),
                        anchor: Anchor::Object,
                    },
                    selection: Selection::Conditions(Conditions {
                        face1: Condition {
                            lower: b(10.0, true),
                            upper: b(80.0, false),
                            negate: false,
                        },
                        face2: Condition {
                            lower: b(90.0, true),
                            upper: b(90.0, true),
                            negate: true,
                        },
                        normals: Condition {
                            lower: b(30.0, false),
                            upper: None,
                            negate: false,
                        },
                        relation: Relation::Less,
                        reflection: ReflectionOp::ReverseDiff,
                        reflection_range: Condition {
                            lower: None,
                            upper: b(0.5, true),
                            negate: false,
                        },
                    }),
                },
                LightSpec {
                    light: VirtualLight {
                        illumination: Illumination::Diffuse,
                        source: Source::Direction(DVec3::Y),
                        anchor: Anchor::Observer,
                    },
                    selection: Selection::Contour,
                },
            ],
            combination: Some(Combination {
                first: Term {
                    light: 0,
                    selected: true,
                },
                rest: vec![
                    (
                        Op::And,
                        Term {
                            light: 1,
                            selected: false,
                        },
                    ),
                    (
                        Op::Or,
                        Term {
                            light: 2,
                            selected: true,
                        },
                    ),
                ],
            }),
            edge_rules: vec![
                EdgeRule {
                    edges: EdgeSet::Border,
                    light: None,
                    attribute: EdgeAttribute::Never,
                },
                EdgeRule {
                    edges: EdgeSet::Pairs(vec![[0, 1]]),
                    light: Some(2),
                    attribute: EdgeAttribute::Always,
                },
                EdgeRule {
                    edges: EdgeSet::Inside {
                        min: Vec3::splat(-1.0),
                        max: Vec3::ZERO,
                    },
                    light: None,
                    attribute: EdgeAttribute::Depends,
                },
            ],
            non_manifold: NonManifold::Split,
        };
        assert_eq!(c, vec![expected]);
    }

    #[test]
    fn conflicting_fields_are_refused_with_their_path() {
        let head = "[camera]\nlook_at = { eye = [0, 0, 3], target = [0, 0, 0] }\n[[objects]]\nkind = \"cube\"\n";
        for (tail, field, message) in [
            (
                "[[objects.virtual_lights]]\nobserver = true\ndirection = [1, 0, 0]\n",
                "objects[0].virtual_lights[0]",
                "at most one of",
            ),
            (
                "[[objects.virtual_lights]]\nanchor = \"object\"\n",
                "objects[0].virtual_lights[0].anchor",
                "no coordinates",
            ),
            (
                "[[objects.virtual_lights]]\nexponent = 3\n",
                "objects[0].virtual_lights[0].exponent",
                "only a specular",
            ),
            (
                "[[objects.virtual_lights]]\nselect = \"contour\"\nface1 = { gt = 3 }\n",
                "objects[0].virtual_lights[0].select",
                "takes no",
            ),
            (
                "[[objects.virtual_lights]]\nreflection = \"sum\"\n",
                "objects[0].virtual_lights[0].reflection",
                "come together",
            ),
            (
                "[[objects.virtual_lights]]\nface2 = { eq = 3, lt = 5 }\n",
                "objects[0].virtual_lights[0].face2",
                "no other bound",
            ),
            (
                "line_combination = [{ op = \"and\", light = 0 }]\n",
                "objects[0].line_combination[0].op",
                "no operator",
            ),
            (
                "[[objects.edge_attributes]]\nedges = \"all\"\nlight = 1\nattribute = \"never\"\n",
                "objects[0].edge_attributes[0].light",
                "does not exist",
            ),
        ] {
            let e = parse_scene(
                &format!("{head}{tail}"),
                Path::new("t.toml"),
                Path::new(""),
                &Overrides::default(),
            )
            .expect_err(tail);
            assert_eq!(e.field, field, "{tail}");
            assert!(e.message.contains(message), "{tail}: {}", e.message);
            assert!(e.position.is_some(), "{tail}");
        }
    }
}
