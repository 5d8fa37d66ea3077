//! Topic patterns: ROS names where `*` stands for any part of a name between
//! slashes ([`glob_match`]), checked before the observer starts
//! ([`check_pattern`]).

/// Whether `name` matches `pattern`, where `*` stands for any run of characters
/// without a `/`.
pub fn glob_match(pattern: &str, name: &str) -> bool {
    fn go(p: &[u8], n: &[u8]) -> bool {
        match p.split_first() {
            None => n.is_empty(),
            Some((b'*', rest)) => (0..=n.len())
                .take_while(|&k| k == 0 || n[k - 1] != b'/')
                .any(|k| go(rest, &n[k..])),
            Some((c, rest)) => n.first() == Some(c) && go(rest, &n[1..]),
        }
    }
    go(pattern.as_bytes(), name.as_bytes())
}

/// Checks that `pattern` can name ROS topics.
pub fn check_pattern(pattern: &str) -> anyhow::Result<()> {
    let ok = pattern.starts_with('/')
        && pattern.len() > 1
        && !pattern.contains("//")
        && !pattern.contains("**")
        && pattern
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'/' | b'*'));
    if ok {
        Ok(())
    } else {
        anyhow::bail!(
            "topic pattern `{pattern}` is not a ROS topic name: names start with `/` and hold letters, digits, `_` and `/`; one `*` stands for any part of a name between slashes, e.g. /cf*/pose"
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn globs_stay_within_a_name_segment() {
        assert!(glob_match("/cf*/pose", "/cf12/pose"));
        assert!(glob_match("/arena/*", "/arena/entities"));
        assert!(glob_match("/tf", "/tf"));
        assert!(!glob_match("/tf", "/tf_static"));
        assert!(!glob_match("/cf*/pose", "/cf1/x/pose"));
        assert!(!glob_match("/arena/*", "/arena/a/b"));
        assert!(glob_match("/*/pose", "/cf3/pose"));
    }

    #[test]
    fn patterns_must_be_topic_names() {
        assert!(check_pattern("/cf*/pose").is_ok());
        for bad in [
            "cf*/pose",
            "/",
            "/cf?/pose",
            "/a//b",
            "/cf[1-3]/pose",
            "/cf**/pose",
        ] {
            let err = check_pattern(bad).unwrap_err().to_string();
            assert!(err.contains(bad), "{err}");
        }
    }
}
