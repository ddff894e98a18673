quick: true
angles: [0, 95]
