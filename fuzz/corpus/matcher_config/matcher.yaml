backend: sgm
sgm:
  median: 5
