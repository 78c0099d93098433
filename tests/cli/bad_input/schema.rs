//! Every system runs once, and the metrics it produces are exactly its declared schema.

use super::*;

/// The produced metrics of one run have exactly the declared shapes (an empty array may be an
/// event list), and every declared metric is produced.
fn assert_schema(name: &str, declared: &Schema, metrics: &serde_json::Value) {
    let produced = Schema::of_metrics(metrics);
    for (n, shape) in &produced.entries {
        let d = declared.get(n);
        let empty_array = rehabtune::tune::objective::lookup(metrics, n)
            .and_then(|v| v.as_array())
            .is_some_and(|a| a.is_empty());
        assert!(
            d == Some(*shape) || (empty_array && d == Some(Shape::Events)),
            "{name}: produced metric `{n}` is {shape}, declared {d:?}"
        );
    }
    for (n, _) in &declared.entries {
        assert!(
            produced.get(n).is_some(),
            "{name}: declared metric `{n}` is not produced"
        );
    }
}

#[test]
fn the_schemas_are_what_the_systems_produce() {
    use rehabtune::tune::system_by_name;
    for (name, preset) in [
        ("synthetic", None),
        ("gait", Some(toml::Value::Integer(3))),
        ("bws", Some(toml::Value::String("squat".into()))),
        ("full", Some(toml::Value::Integer(1))),
    ] {
        let system = system_by_name(name).unwrap();
        let mut config = system.base(preset.as_ref()).unwrap();
        config.gait.duration = 8.0;
        let metrics = system.run(&config).unwrap();
        assert_eq!(metrics["status"], "ok", "{name}: {metrics}");
        assert_schema(name, &system.schema(), &metrics);
    }
}
