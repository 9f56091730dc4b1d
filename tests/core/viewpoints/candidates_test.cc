// Tests of core/viewpoints/candidates (issue 9).
