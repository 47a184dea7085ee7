defaults:
  - base_regularizer
  - _self_
name: none
