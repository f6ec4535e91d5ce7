# element tests
