# prep: (sources listed here by the module)
