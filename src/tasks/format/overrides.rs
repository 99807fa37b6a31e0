//! `[robot.NAME]`: the per-robot sections of a task file, merged into the task before it is read
//! ([`super::TaskSpec::parse_for`]).

/// Merges a `[robot.NAME]` section into the task: tables key by key, an array of tables element
/// by element (the section's i-th entry into the task's i-th; it may have fewer, not more),
/// anything else replaced.
pub(super) fn merge_override(
    base: &mut toml::Value,
    over: &toml::Value,
    at: &str,
) -> Result<(), String> {
    use toml::Value;
    match (base, over) {
        (Value::Table(b), Value::Table(o)) => {
            for (k, v) in o {
                let here = format!("{at}.{k}");
                match b.get_mut(k) {
                    Some(bv) => merge_override(bv, v, &here)?,
                    None => {
                        b.insert(k.clone(), v.clone());
                    }
                }
            }
            Ok(())
        }
        (Value::Array(b), Value::Array(o))
            if !o.is_empty() && o.iter().all(Value::is_table) && b.iter().all(Value::is_table) =>
        {
            if o.len() > b.len() {
                return Err(format!(
                    "`{at}` has {} entries, the task {} (expected at most as many: entry i overrides the task's i-th)",
                    o.len(),
                    b.len()
                ));
            }
            for (i, v) in o.iter().enumerate() {
                merge_override(&mut b[i], v, &format!("{at}[{i}]"))?;
            }
            Ok(())
        }
        (b, o) => {
            *b = o.clone();
            Ok(())
        }
    }
}
