# train: (sources listed here by the module)
