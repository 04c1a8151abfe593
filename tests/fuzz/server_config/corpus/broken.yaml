models: [oops
