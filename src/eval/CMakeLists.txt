# eval: (sources listed here by the module)
