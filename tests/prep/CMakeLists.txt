# tests of src/prep
