// Tests of core/viewpoints/conventional_patterns (issue 9).
