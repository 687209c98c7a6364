# synth: (sources listed here by the module)
