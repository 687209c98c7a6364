# infer: (sources listed here by the module)
