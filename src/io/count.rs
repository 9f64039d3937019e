//! Counts in words: "1 thread", "2 threads" (messages and reports).

/// `n` followed by `one` or, unless `n` is 1, `many`.
pub fn count(n: usize, one: &str, many: &str) -> String {
    if n == 1 {
        format!("1 {one}")
    } else {
        format!("{n} {many}")
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn one_is_singular() {
        assert_eq!(super::count(1, "thread", "threads"), "1 thread");
        assert_eq!(super::count(0, "robot", "robots"), "0 robots");
        assert_eq!(super::count(20, "point", "points"), "20 points");
    }
}
