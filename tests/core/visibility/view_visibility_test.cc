// Tests of core/visibility/view_visibility (issue 9).
