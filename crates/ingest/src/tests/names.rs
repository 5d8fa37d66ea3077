//! Unit tests of robot-name matching and ordering.

use crate::{match_star, robot_key};

#[test]
fn star_patterns() {
    assert_eq!(match_star("/cf*/pose", "/cf12/pose"), Some("12"));
    assert_eq!(match_star("/cf*/pose", "/cf/pose"), None);
    assert_eq!(match_star("/cf*/pose", "/cf1/odom"), None);
    assert_eq!(match_star("/cf*/pose", "/cf1/x/pose"), None);
    assert_eq!(match_star("cf*", "cf3"), Some("3"));
}

#[test]
fn robots_sort_by_number() {
    let mut names = vec!["10", "2", "1"];
    names.sort_by_key(|n| robot_key(n));
    assert_eq!(names, ["1", "2", "10"]);
}
