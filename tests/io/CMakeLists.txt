# Tests of src/io; each file mirrors a source file.
