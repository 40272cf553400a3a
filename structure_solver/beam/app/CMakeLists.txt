# app added next
