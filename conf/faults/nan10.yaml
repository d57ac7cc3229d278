# 10 % of lane readings are NaN (a broken feed); the sanitiser holds the last valid value.
kind: nan
rate: 0.1
