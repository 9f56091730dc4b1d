// Tests of core/viewpoints/coverage_rules (issue 9).
