# subprocess tests of the CLI
