# Tests of src/models; each file mirrors a source file.
