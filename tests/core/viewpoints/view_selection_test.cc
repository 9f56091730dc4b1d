// Tests of core/viewpoints/view_selection (issue 9).
