# The perception library and processes arrive with issue 3.
