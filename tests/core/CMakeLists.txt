# Tests of src/core; each file mirrors a source file.
