# model: (sources listed here by the module)
